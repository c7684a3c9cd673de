"""JSBSim's ``FGLinearization`` about the current (trimmed) state, as an SI :class:`LinearModel`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cosim.flight._jsbsim import jsbsim
from cosim.flight.frames import M_PER_FT

#: JSBSim linearization names -> (SI name, factor from JSBSim unit to SI).
_UNITS = {
    "Vt": ("airspeed_m_s", M_PER_FT),
    "Alpha": ("alpha_rad", 1.0),
    "Theta": ("pitch_rad", 1.0),
    "Q": ("q_rad_s", 1.0),
    "Rpm0": ("engine_rpm", 1.0),
    "Beta": ("beta_rad", 1.0),
    "Phi": ("roll_rad", 1.0),
    "P": ("p_rad_s", 1.0),
    "Psi": ("heading_rad", 1.0),
    "R": ("r_rad_s", 1.0),
    "Latitude": ("latitude_rad", 1.0),
    "Longitude": ("longitude_rad", 1.0),
    "Alt": ("altitude_m", M_PER_FT),
}
#: JSBSim's input names -> the names of :class:`cosim.flight.controls.Controls`.
_INPUTS = {"ThtlCmd": "throttle", "DaCmd": "aileron", "DeCmd": "elevator", "DrCmd": "rudder"}


@dataclass(frozen=True)
class LinearModel:
    """Linear model dx/dt = A x + B u, y = C x + D u about a trim point, in SI.

    States and outputs follow JSBSim's FGLinearization order; speeds are in m/s, altitude in m,
    angles in rad, rates in rad/s, engine speed in rpm. Inputs are the normalized commands
    (throttle, aileron, elevator, rudder) with the sign conventions of
    :class:`cosim.flight.controls.Controls`.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    x_names: tuple[str, ...]
    u_names: tuple[str, ...]
    y_names: tuple[str, ...]
    x0: np.ndarray
    u0: np.ndarray

    def index(self, name: str) -> int:
        """Index of a state name in ``x_names``."""
        return self.x_names.index(name)


def linearize(fdm: jsbsim.FGFDMExec) -> LinearModel:
    """Linear model about the current (trimmed) state of `fdm`, from ``jsbsim.FGLinearization``, in SI.

    Parameters
    ----------
    fdm : jsbsim.FGFDMExec
        The model, trimmed. JSBSim does *not* leave it as it was: measured after a trimmed orbit,
        the pitch moves by 0.03 rad, the velocity by 1 m/s and fuel is burnt. Linearize a private
        model, never the one flying (as :func:`cosim.flight.autopilot.linearize_design_point` does).

    Returns
    -------
    LinearModel

    Notes
    -----
    JSBSim's states (ft, ft/s) are scaled to SI: x_SI = S x_JSBSim, so A_SI = S A S^-1,
    B_SI = S B, C_SI = S C S^-1, D_SI = S D.
    """
    lin = jsbsim.FGLinearization(fdm)
    A, B, C, D = (np.asarray(m, dtype=float) for m in lin.state_space)
    xn, un, yn = tuple(lin.x_names), tuple(lin.u_names), tuple(lin.y_names)
    sx = np.array([_UNITS[n][1] for n in xn])
    sy = np.array([_UNITS[n][1] for n in yn])
    A = (sx[:, None] * A) / sx[None, :]
    B = sx[:, None] * B
    C = (sy[:, None] * C) / sx[None, :]
    D = sy[:, None] * D
    return LinearModel(
        A=A,
        B=B,
        C=C,
        D=D,
        x_names=tuple(_UNITS[n][0] for n in xn),
        u_names=tuple(_INPUTS.get(n, n) for n in un),
        y_names=tuple(_UNITS[n][0] for n in yn),
        x0=np.asarray(lin.x0, dtype=float) * sx,
        u0=np.asarray(lin.u0, dtype=float),
    )
