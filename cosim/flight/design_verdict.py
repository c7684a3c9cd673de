"""Whether an autopilot design may fly: its closed loop stable on its own linear model, its plant physical.

A design is refused (:class:`DesignRejectedError`), never cached and never flown, when

- its closed loop (every loop closed, path mode, with the control delay) has a pole with a
  non-negative real part on the very linear model it was designed on; or
- its open-loop design model has a pole faster than :data:`OPEN_LOOP_POLE_BOUND_S` on the
  unstable side. The towplane's physical modes are the short period, roll subsidence and Dutch
  roll (all stable) and the phugoid and spiral, which are slow (measured at the baseline:
  +0.003 /s at most; a spiral that doubles in 5 s would be unflyable by hand, let alone towing);
  a faster unstable pole is an artefact of the linearization (issue 18: +2.16 /s from JSBSim's
  own linearization at the rounded baseline).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

#: Largest real part [1/s] of an open-loop pole of the design model that a physical mode of this
#: class of aircraft explains (a divergence doubling in 3.5 s or slower).
OPEN_LOOP_POLE_BOUND_S = 0.2


class DesignRejectedError(RuntimeError):
    """An autopilot design that must not fly (unstable closed loop or unphysical plant)."""


@dataclass(frozen=True)
class DesignVerdict:
    """The stability check of a design on its own linear model.

    Attributes
    ----------
    closed_loop_max_real_s : float
        Largest real part of the closed-loop poles [1/s] (every loop closed, path mode).
    open_loop_max_real_s : float
        Largest real part of the open-loop design model's aircraft poles [1/s].
    open_loop_bound_s : float
        :data:`OPEN_LOOP_POLE_BOUND_S` as applied.
    """

    closed_loop_max_real_s: float
    open_loop_max_real_s: float
    open_loop_bound_s: float = OPEN_LOOP_POLE_BOUND_S

    @property
    def stable(self) -> bool:
        """True when every closed-loop pole is in the open left half-plane."""
        return self.closed_loop_max_real_s < 0.0

    @property
    def physical(self) -> bool:
        """True when no open-loop pole is faster than the bound on the unstable side."""
        return self.open_loop_max_real_s <= self.open_loop_bound_s

    @property
    def accepted(self) -> bool:
        """True when the design may fly."""
        return self.stable and self.physical

    def message(self) -> str:
        """One line saying why a design is refused (empty when accepted)."""
        reasons = []
        if not self.stable:
            reasons.append(f"its closed loop is unstable (pole at {self.closed_loop_max_real_s:+.3g} /s)")
        if not self.physical:
            reasons.append(
                f"its open-loop model has a pole at {self.open_loop_max_real_s:+.3g} /s, faster than "
                f"any physical mode (bound {self.open_loop_bound_s:+.3g} /s)"
            )
        return "autopilot design refused: " + " and ".join(reasons) if reasons else ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (kept with a cached design)."""
        return {**asdict(self), "stable": self.stable, "accepted": self.accepted}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> DesignVerdict:
        """The verdict stored by :meth:`to_dict` (raises KeyError, TypeError or ValueError if malformed)."""
        values = {name: float(data[name]) for name in ("closed_loop_max_real_s", "open_loop_max_real_s",
                                                      "open_loop_bound_s")}  # fmt: skip
        return cls(**values)

    def require(self) -> None:
        """Raise :class:`DesignRejectedError` unless the design is accepted."""
        if not self.accepted:
            raise DesignRejectedError(self.message())
