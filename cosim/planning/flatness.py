"""The flatness inverse: drogue path -> every node's motion, the link tensions and the towplane path.

The lumped cable of :mod:`cosim.physics.cable` is differentially flat with the drogue position as flat
output (Murray 1996). With T_j = tau_j t_j the tension force of link j (t_j its unit tangent,
pointing up the cable), Newton's law at node j reads::

    T_j = m_j a_j + T_{j+1} - f_j(q_j, v_j, t_j),     T_{n+1} = 0,
    q_{j-1} = q_j + l t_j,

where f_j is the node's weight, the drag of link j (which depends on t_j = T_j/|T_j|: a small
fixed point, solved by Newton's method) and, at the drogue, the drogue's drag.

The algorithm (DESIGN.md section 3) works on whole, padded time histories, one level at a time:

1. the drogue's position, velocity and acceleration come from the path (analytic derivatives);
2. at level j the tension T_j is solved for all times at once;
3. the tangent history t_j(t) is differentiated twice with a zero-phase spectral method in the
   path's rotating reference frame (where circles are constants and transitions are smooth steps
   with flat ends), with a low-pass tied to the link's cut-off frequency
   omega_c,j = 2 sqrt(tau_j / (m_j l)): content above ``cutoff_fraction * omega_c,j`` is removed
   (a raised-cosine roll-off from half that frequency), because the inverse chain amplifies it
   exponentially;
4. q_{j-1} = q_j + l t_j, v_{j-1} = v_j + l dt_j/dt, a_{j-1} = a_j + l d2t_j/dt2.

Periodic paths sampled over whole periods use the FFT directly; other paths are padded with
their own steady orbits (``padding_s`` before and after) and differentiated by the cosine
transform (even extension), and the padding is discarded. ``method="causal"`` is the paper's
scheme (backward differences of each node's position history), kept to reproduce its failure.

:func:`closed_form_inverse` is the paper's drag-free closed form (its equations 4 and 5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np

from cosim.physics.cable import CableModel
from cosim.physics.cable.forces import (
    drogue_drag,
    link_drag,
    link_drag_coefficients,
    link_drag_tangent_derivative,
    node_force,
)
from cosim.physics.cable.kernels import quintic_basis_formula
from cosim.physics.cable.stepping import link_cutoff_rad_s
from cosim.planning.planned_path import PlannedPath

_jit = numba.njit(cache=True)

#: Default fraction of a link's cut-off frequency kept by the low-pass.
CUTOFF_FRACTION = 0.7
#: Default padding of non-periodic windows [s].
PADDING_S = 120.0
#: Relative tolerance of the tension fixed point.
NEWTON_TOLERANCE = 1e-13
#: A drogue request that moves more than this when band-limited is reported [m].
BAND_TOLERANCE_M = 1e-3
#: Values beyond this are taken as a diverged inverse (the causal scheme at small steps) [m].
DIVERGENCE_LIMIT_M = 1e7


# ---------------------------------------------------------------------------------------- forces
# The force law is that of the cable model, :mod:`cosim.physics.cable.forces`, applied here sample
# by sample over whole time histories with the tangent given (not computed from the node above).


def _air(model: CableModel, z: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Density and air-relative velocity at node altitudes `z` (k,) with velocities `v` (k, 3)."""
    return model.atmosphere.density(z), v - model.wind.velocity(z)


def _drag_coefficients(model: CableModel, rho: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    c = model.cable
    return link_drag_coefficients(rho, c.diameter_m, c.drag_normal, c.drag_tangential, c.link_length_m)


def _node_loads(model: CableModel, node: int) -> tuple[float, float]:
    """(C_D A of a drogue on node `node` or 0, the node's weight m g)."""
    area = model.drogue.drag_area_m2 if node == model.links else 0.0
    return area, float(model.masses_kg[node - 1] * model.gravity)


@_jit
def _node_forces_loop(cn, ct, rho, drogue_area, weight, vrel, u, out):
    for k in range(u.shape[0]):
        out[k, 0], out[k, 1], out[k, 2] = node_force(
            cn[k], ct[k], rho[k], drogue_area, weight,
            vrel[k, 0], vrel[k, 1], vrel[k, 2], u[k, 0], u[k, 1], u[k, 2],
        )  # fmt: skip


@_jit
def _drogue_drag_loop(rho, drogue_area, vrel, out):
    for k in range(vrel.shape[0]):
        out[k, 0], out[k, 1], out[k, 2] = drogue_drag(rho[k], drogue_area, vrel[k, 0], vrel[k, 1], vrel[k, 2])


@_jit
def _tension_loop(cn, ct, vrel, rhs, guess, tol, out):
    """Newton's method on T = rhs - D(T/|T|) at every sample; returns the largest iteration count."""
    jac = np.empty((3, 3))
    J = np.empty((3, 3))
    worst = 0
    for k in range(rhs.shape[0]):
        bx, by, bz = rhs[k, 0], rhs[k, 1], rhs[k, 2]
        scale = max(math.sqrt(bx * bx + by * by + bz * bz), 1e-300)
        ux, uy, uz = guess[k, 0], guess[k, 1], guess[k, 2]
        vx, vy, vz = vrel[k, 0], vrel[k, 1], vrel[k, 2]
        dx, dy, dz = link_drag(cn[k], ct[k], vx, vy, vz, ux, uy, uz)
        tx, ty, tz = bx - dx, by - dy, bz - dz
        it = 0
        while it < 60:
            it += 1
            norm = math.sqrt(tx * tx + ty * ty + tz * tz)
            if norm > 1e-12 * scale:
                ux, uy, uz = tx / norm, ty / norm, tz / norm
            else:
                norm = 1e-12 * scale
            dx, dy, dz = link_drag(cn[k], ct[k], vx, vy, vz, ux, uy, uz)
            rx, ry, rz = tx - bx + dx, ty - by + dy, tz - bz + dz
            if math.sqrt(rx * rx + ry * ry + rz * rz) <= tol * scale:
                break
            # J = I + dD/du (I - u u^T)/|T|
            link_drag_tangent_derivative(cn[k], ct[k], vx, vy, vz, ux, uy, uz, jac)
            uu = (ux, uy, uz)
            for i in range(3):
                for m in range(3):
                    s = jac[i, m] - (jac[i, 0] * ux + jac[i, 1] * uy + jac[i, 2] * uz) * uu[m]
                    J[i, m] = (1.0 if i == m else 0.0) + s / norm
            # solve J step = -r by Cramer's rule
            a, b, c = J[0, 0], J[0, 1], J[0, 2]
            d, e, f = J[1, 0], J[1, 1], J[1, 2]
            g, h, i2 = J[2, 0], J[2, 1], J[2, 2]
            c0 = e * i2 - f * h
            c1 = f * g - d * i2
            c2 = d * h - e * g
            det = a * c0 + b * c1 + c * c2
            if det == 0.0:
                break
            sx = (-rx * c0 - ry * (c * h - b * i2) - rz * (b * f - c * e)) / det
            sy = (-rx * c1 - ry * (a * i2 - c * g) - rz * (c * d - a * f)) / det
            sz = (-rx * c2 - ry * (b * g - a * h) - rz * (a * e - b * d)) / det
            step = math.sqrt(sx * sx + sy * sy + sz * sz)
            if step > 0.5 * norm:  # damp steps that would swing T through the origin
                fac = 0.5 * norm / step
                sx, sy, sz = sx * fac, sy * fac, sz * fac
            tx, ty, tz = tx + sx, ty + sy, tz + sz
        out[k, 0], out[k, 1], out[k, 2] = tx, ty, tz
        if it > worst:
            worst = it
    return worst


def node_external_forces(
    model: CableModel, node: int, positions_m: np.ndarray, velocities_m_s: np.ndarray, tangents: np.ndarray
) -> np.ndarray:
    """External force on node `node` (weight, drag of its link, drogue drag) over a history.

    The vectorised (over time) counterpart of :meth:`cosim.physics.cable.CableModel.external_forces`,
    with the tangent of link `node` given instead of computed from the node above.

    Parameters
    ----------
    model : CableModel
    node : int
        Node index j in 1..n (node n carries the drogue).
    positions_m, velocities_m_s : numpy.ndarray, shape (k, 3)
        The node's position and velocity.
    tangents : numpy.ndarray, shape (k, 3)
        Unit tangent of link j, pointing up the cable.

    Returns
    -------
    numpy.ndarray, shape (k, 3)
    """
    q = np.atleast_2d(np.asarray(positions_m, float))
    rho, vrel = _air(model, q[:, 2], np.atleast_2d(np.asarray(velocities_m_s, float)))
    cn, ct = _drag_coefficients(model, rho)
    u = np.atleast_2d(np.asarray(tangents, float))
    out = np.empty_like(vrel)
    _node_forces_loop(
        np.ascontiguousarray(cn), np.ascontiguousarray(ct), np.ascontiguousarray(rho),
        *_node_loads(model, node), np.ascontiguousarray(vrel), np.ascontiguousarray(u), out,
    )  # fmt: skip
    return out


def _drogue_drag(model: CableModel, rho: np.ndarray, vrel: np.ndarray) -> np.ndarray:
    """The drogue's drag over a history (k, 3) (:func:`cosim.physics.cable.forces.drogue_drag`)."""
    out = np.empty_like(vrel)
    _drogue_drag_loop(np.ascontiguousarray(rho), model.drogue.drag_area_m2, np.ascontiguousarray(vrel), out)
    return out


def _solve_tension(
    cn: np.ndarray, ct: np.ndarray, vrel: np.ndarray, rhs: np.ndarray, guess_u: np.ndarray, tol: float
) -> tuple[np.ndarray, int]:
    """Solve T = rhs - D(T/|T|) for the tension force T at every time (Newton's method).

    D is the link drag of :func:`cosim.physics.cable.forces.link_drag`; D(u) = D(-u), so the
    solution does not depend on the sign chosen for the tangent. Returns (T (k, 3), the largest
    iteration count).
    """
    out = np.empty_like(rhs)
    its = _tension_loop(
        np.ascontiguousarray(cn),
        np.ascontiguousarray(ct),
        np.ascontiguousarray(vrel),
        np.ascontiguousarray(rhs),
        np.ascontiguousarray(guess_u),
        float(tol),
        out,
    )
    return out, int(its)


# ---------------------------------------------------------------------------------------- spectral tools


def _taper(omega: np.ndarray, cutoff: float, passband: float = 0.5) -> np.ndarray:
    """Zero-phase low-pass: 1 below `passband` * cutoff, raised-cosine roll-off to 0 at the cut-off."""
    lo = passband * cutoff
    h = np.ones_like(omega)
    mid = (omega > lo) & (omega < cutoff)
    h[mid] = 0.5 * (1.0 + np.cos(math.pi * (omega[mid] - lo) / (cutoff - lo)))
    h[omega >= cutoff] = 0.0
    return h


class SpectralDifferentiator:
    """Zero-phase derivatives of whole sampled histories.

    Parameters
    ----------
    samples : int
        Number of samples N.
    dt_s : float
        Sample spacing [s].
    periodic : bool
        True: the history is one or more whole periods (FFT). False: cosine transform, i.e. the
        FFT of the even extension of length 2N - 2 (smooth if the history's ends are flat).
    """

    def __init__(self, samples: int, dt_s: float, periodic: bool, passband: float = 0.5):
        self.passband = passband
        self.samples = samples
        self.dt_s = dt_s
        self.periodic = periodic
        self.length = samples if periodic else 2 * samples - 2
        self.omega = 2.0 * math.pi * np.fft.rfftfreq(self.length, dt_s)
        self.nyquist_rad_s = math.pi / dt_s
        self.transforms = 0

    def __call__(
        self, x: np.ndarray, cutoff_rad_s: float | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Filtered history and its first two derivatives, each shaped like `x` (N, c)."""
        ext = x if self.periodic else np.concatenate([x, x[-2:0:-1]], axis=0)
        X = np.fft.rfft(ext, axis=0)
        self.transforms += 1
        w = self.omega
        h = np.ones_like(w) if cutoff_rad_s is None else _taper(w, cutoff_rad_s, self.passband)
        if self.length % 2 == 0:
            h = h.copy()
            h[-1] = 0.0  # the Nyquist term has no consistent derivative
        X *= h[:, None]
        n, m = self.length, self.samples
        out0 = np.fft.irfft(X, n, axis=0)[:m]
        out1 = np.fft.irfft(X * (1j * w)[:, None], n, axis=0)[:m]
        out2 = np.fft.irfft(X * (-(w * w))[:, None], n, axis=0)[:m]
        return out0, out1, out2


def _causal_derivatives(x: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The paper's scheme: velocity and acceleration from the last two stored values."""
    v = np.empty_like(x)
    a = np.empty_like(x)
    v[1:] = (x[1:] - x[:-1]) / dt
    v[0] = v[1]
    a[2:] = (x[2:] - 2.0 * x[1:-1] + x[:-2]) / dt**2
    a[:2] = a[2]
    return v, a


@dataclass
class _Frame:
    """Rotating reference frame: phase about the vertical axis through `center` and its rates."""

    phi: np.ndarray
    dphi: np.ndarray
    ddphi: np.ndarray
    center: np.ndarray

    def to_rotating(self, x: np.ndarray, *, translate: bool) -> np.ndarray:
        c, s = np.cos(self.phi), np.sin(self.phi)
        dx = x[:, 0] - (self.center[0] if translate else 0.0)
        dy = x[:, 1] - (self.center[1] if translate else 0.0)
        return np.stack([c * dx + s * dy, -s * dx + c * dy, x[:, 2]], axis=1)

    def to_inertial(self, xi, dxi, ddxi, *, translate: bool):
        """Inertial value, velocity and acceleration from rotating-frame ones (xi = R^T x)."""
        w, dw = self.dphi[:, None], self.ddphi[:, None]

        def J(v):  # z x v in the plane
            return np.stack([-v[:, 1], v[:, 0]], axis=1)

        h0 = xi[:, :2]
        h1 = dxi[:, :2] + w * J(h0)
        h2 = ddxi[:, :2] + 2.0 * w * J(dxi[:, :2]) + dw * J(h0) - w * w * h0
        c, s = np.cos(self.phi)[:, None], np.sin(self.phi)[:, None]

        def rot(h):
            return np.concatenate([c * h[:, :1] - s * h[:, 1:], s * h[:, :1] + c * h[:, 1:]], axis=1)

        out = []
        for h, zc in ((h0, xi[:, 2:]), (h1, dxi[:, 2:]), (h2, ddxi[:, 2:])):
            out.append(np.concatenate([rot(h), zc], axis=1))
        if translate:
            out[0][:, :2] += self.center
        return out


# ---------------------------------------------------------------------------------------- results


@dataclass
class CableViolation:
    """One kind of infeasibility on one link (or the drogue request), over some times.

    Attributes
    ----------
    kind : str
        ``"slack"`` (negative tension), ``"band_limit"`` (the request has content above the
        cable's cut-off: the plan had to change it by more than the tolerance) or
        ``"diverged"`` (the numerical inverse blew up; the causal scheme does at small steps).
    link : int or None
        Link index 1..n (None for the drogue request).
    times_s : numpy.ndarray
        Every sample time at which the condition holds.
    worst : float
        Most negative tension [N], largest deviation [m], or the level at which it diverged.
    """

    kind: str
    link: int | None
    times_s: np.ndarray
    worst: float
    dt_s: float = 0.0

    @property
    def spans_s(self) -> list[tuple[float, float]]:
        """Contiguous runs of `times_s` (on the sample grid) as (first, last) pairs."""
        t = self.times_s
        if t.size == 0:
            return []
        gaps = np.nonzero(np.diff(t) > 1.5 * self.dt_s)[0]
        starts = np.concatenate([[0], gaps + 1])
        ends = np.concatenate([gaps, [t.size - 1]])
        return [(float(t[a]), float(t[b])) for a, b in zip(starts, ends, strict=True)]

    def to_dict(self) -> dict:
        """The violation as a JSON-ready dict."""
        return {"kind": self.kind, "link": self.link, "worst": self.worst, "spans_s": self.spans_s}

    def __str__(self) -> str:
        where = "drogue request" if self.link is None else f"link {self.link}"
        spans = ", ".join(f"{a:.2f}-{b:.2f} s" for a, b in self.spans_s[:5])
        return f"{self.kind} on {where}: worst {self.worst:.4g} at {spans}"


@dataclass
class FeasibilityReport:
    """Whether the commanded drogue path can be produced by the cable, and where not."""

    violations: list[CableViolation] = field(default_factory=list)
    min_tension_N: float = math.nan
    max_tension_N: float = math.nan
    request_deviation_max_m: float = 0.0
    min_tension_link: int = 0

    @property
    def feasible(self) -> bool:
        """True when no violation was found."""
        return not self.violations

    @property
    def violating_times_s(self) -> np.ndarray:
        """Every time at which some violation holds, sorted."""
        if not self.violations:
            return np.zeros(0)
        return np.unique(np.concatenate([v.times_s for v in self.violations]))

    def to_dict(self) -> dict:
        """The report as a JSON-ready dict."""
        return {
            "feasible": self.feasible,
            "min_tension_N": self.min_tension_N,
            "max_tension_N": self.max_tension_N,
            "min_tension_link": self.min_tension_link,
            "request_deviation_max_m": self.request_deviation_max_m,
            "violations": [v.to_dict() for v in self.violations],
        }

    def summary(self) -> str:
        """One line for logs."""
        if self.feasible:
            return f"feasible: tensions {self.min_tension_N:.1f}..{self.max_tension_N:.1f} N"
        return "infeasible: " + "; ".join(str(v) for v in self.violations)


@dataclass
class FlatnessTrajectory:
    """Result of :func:`invert`: the whole cable's motion implied by a drogue path.

    Node index j runs 0..n: node 0 is the tow point, node n the drogue.

    Attributes
    ----------
    time_s : numpy.ndarray, shape (N,)
    positions_m, velocities_m_s, accelerations_m_s2 : numpy.ndarray, shape (N, n + 1, 3)
        Every node's motion (ENU).
    tensions_N : numpy.ndarray, shape (N, n)
        Tension of links 1..n (negative: the link would have to push).
    tangents : numpy.ndarray, shape (N, n, 3)
        Unit tangent of links 1..n (up the cable).
    force_on_towplane_N : numpy.ndarray, shape (N, 3)
        -tau_1 t_1.
    drogue_request_m : numpy.ndarray, shape (N, 3)
        The path that was asked for (the plan's drogue path is ``positions_m[:, -1]``; they
        differ where the request had to be band-limited).
    cutoff_rad_s : numpy.ndarray, shape (n,)
        Low-pass frequency used at each link (NaN for the causal scheme).
    feasibility : FeasibilityReport
    method : str
    periodic : bool
    padding_s : float
    fft_count, newton_iterations : int
        Cost counters.
    """

    time_s: np.ndarray
    positions_m: np.ndarray
    velocities_m_s: np.ndarray
    accelerations_m_s2: np.ndarray
    tensions_N: np.ndarray
    tangents: np.ndarray
    force_on_towplane_N: np.ndarray
    drogue_request_m: np.ndarray
    cutoff_rad_s: np.ndarray
    feasibility: FeasibilityReport
    method: str
    periodic: bool
    padding_s: float
    links: int
    link_length_m: float
    fft_count: int = 0
    newton_iterations: int = 0
    filter_removed_m: np.ndarray | None = None
    towplane_altitude_m: float | None = None

    # ---------------------------------------------------------------- views
    @property
    def dt_s(self) -> float:
        """Sample interval [s]."""
        return float(self.time_s[1] - self.time_s[0])

    @property
    def tow_position_m(self) -> np.ndarray:
        """Tow point (node 0) position history (N, 3) [m]."""
        return self.positions_m[:, 0]

    @property
    def tow_velocity_m_s(self) -> np.ndarray:
        """Tow point velocity history (N, 3) [m/s]."""
        return self.velocities_m_s[:, 0]

    @property
    def tow_acceleration_m_s2(self) -> np.ndarray:
        """Tow point acceleration history (N, 3) [m/s^2]."""
        return self.accelerations_m_s2[:, 0]

    @property
    def drogue_m(self) -> np.ndarray:
        """The plan's drogue path (N, 3)."""
        return self.positions_m[:, -1]

    @property
    def top_tension_N(self) -> np.ndarray:
        """Tension of the top link, tau_1 (N,) [N]."""
        return self.tensions_N[:, 0]

    @property
    def request_deviation_m(self) -> np.ndarray:
        """|plan drogue - requested drogue| at each time (N,)."""
        return np.linalg.norm(self.drogue_m - self.drogue_request_m, axis=1)

    @property
    def towplane_altitude_error_m(self) -> float | None:
        """Largest |tow altitude - requested towplane altitude| (if one was given)."""
        if self.towplane_altitude_m is None:
            return None
        return float(np.max(np.abs(self.tow_position_m[:, 2] - self.towplane_altitude_m)))

    def initial_cable_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Nodes 1..n at the first time: (positions (n, 3), velocities (n, 3)), for CableModel.init."""
        return self.positions_m[0, 1:].copy(), self.velocities_m_s[0, 1:].copy()

    def tow_motion(self):
        """The tow point as a callable ``t -> (p, v, a)`` (quintic Hermite through the samples)."""
        return HermiteTrajectory(
            self.time_s, self.tow_position_m, self.tow_velocity_m_s, self.tow_acceleration_m_s2
        )

    def planned_path(self):
        """The plan as a :class:`cosim.planning.planned_path.PlannedPath` (what ``cosim run`` flies)."""
        return PlannedPath.from_trajectory(self)

    def towplane_table(self) -> dict[str, np.ndarray]:
        """Columns of ``towplane_path.csv``: time, tow point p, v, a, the tow force and top tension."""
        return self.planned_path().towplane_table()

    def drogue_table(self) -> dict[str, np.ndarray]:
        """Columns of ``drogue_path.csv``: the plan's drogue path."""
        return self.planned_path().drogue_table()

    def initial_cable_table(self) -> dict[str, np.ndarray]:
        """Columns of ``initial_cable.csv``: node index 0..n, position and velocity at the first time."""
        return self.planned_path().initial_cable_table()

    def to_dict(self) -> dict:
        """Scalar facts for ``plan.json`` (replay figures are added by :mod:`cosim.planning.replay`)."""
        speed = np.linalg.norm(self.tow_velocity_m_s, axis=1)
        return {
            "method": self.method,
            "periodic": self.periodic,
            "padding_s": self.padding_s,
            "dt_s": self.dt_s,
            "t_start_s": float(self.time_s[0]),
            "t_end_s": float(self.time_s[-1]),
            "links": self.links,
            "min_tension_N": self.feasibility.min_tension_N,
            "max_tension_N": self.feasibility.max_tension_N,
            "request_deviation_max_m": self.feasibility.request_deviation_max_m,
            "tow_speed_min_m_s": float(speed.min()),
            "tow_speed_max_m_s": float(speed.max()),
            "tow_acceleration_max_m_s2": float(np.max(np.linalg.norm(self.tow_acceleration_m_s2, axis=1))),
            "tow_altitude_min_m": float(self.tow_position_m[:, 2].min()),
            "tow_altitude_max_m": float(self.tow_position_m[:, 2].max()),
            "feasible": self.feasibility.feasible,
            "feasibility": self.feasibility.to_dict(),
        }


class HermiteTrajectory:
    """Piecewise quintic Hermite interpolant through samples of position, velocity and acceleration.

    Calling it with times (k,) returns (p, v, a), each (k, 3): the form
    :meth:`cosim.physics.cable.CableModel.simulate` expects for prescribed top motion. Outside the
    samples it holds the end interval's polynomial; with `period_s` the motion repeats instead
    (time wraps modulo the period, and the last interval closes onto the first sample).
    """

    def __init__(
        self, time_s: np.ndarray, p: np.ndarray, v: np.ndarray, a: np.ndarray, period_s: float | None = None
    ):
        self.t = np.asarray(time_s, float)
        self.data = np.stack([p, v, a], axis=1)  # (N, 3, 3)
        self.period_s = period_s
        if period_s is not None:
            self.t = np.append(self.t, self.t[0] + period_s)
            self.data = np.concatenate([self.data, self.data[:1]])
        self.calls = 0

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at times `t` (quintic Hermite)."""
        t = np.atleast_1d(np.asarray(t, float))
        if self.period_s is not None:
            t = self.t[0] + np.mod(t - self.t[0], self.period_s)
        self.calls += 1
        k = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.t.size - 2)
        t0 = self.t[k]
        T = (self.t[k + 1] - t0)[:, None]
        s = ((t - t0)[:, None]) / T
        y0, y1 = self.data[k], self.data[k + 1]
        b, db, ddb = quintic_basis_formula(s, T)
        coef = (y0[:, 0], y0[:, 1], y0[:, 2], y1[:, 0], y1[:, 1], y1[:, 2])
        p = sum(bi * ci for bi, ci in zip(b, coef, strict=True))
        v = sum(bi * ci for bi, ci in zip(db, coef, strict=True))
        a = sum(bi * ci for bi, ci in zip(ddb, coef, strict=True))
        return p, v, a


# ---------------------------------------------------------------------------------------- the inverse


def _time_grid(t_s) -> np.ndarray:
    if isinstance(t_s, tuple):
        t0, t1, dt = t_s
        n = int(round((t1 - t0) / dt))
        return t0 + dt * np.arange(n + 1)
    t = np.asarray(t_s, float)
    if t.ndim != 1 or t.size < 4:
        raise ValueError("t_s must be a 1-D array of at least 4 times or a (t0, t1, dt) tuple")
    d = np.diff(t)
    if np.any(d <= 0) or np.ptp(d) > 1e-6 * d.mean():
        raise ValueError("t_s must be uniformly spaced and increasing")
    return t


def _is_whole_periods(path, t: np.ndarray) -> bool:
    period = getattr(path, "period_s", None)
    if not period:
        return False
    dt = t[1] - t[0]
    span = t.size * dt
    k = round(span / period)
    return k >= 1 and abs(span - k * period) <= 1e-9 * span


def _frame_on_grid(path, t: np.ndarray, spectral: SpectralDifferentiator | None) -> _Frame:
    center = np.asarray(getattr(path, "center_m", np.zeros(2)), float)[:2]
    if path.is_analytic or getattr(path, "periodic", False) or spectral is None:
        return _Frame(path.frame_phase(t, 0), path.frame_phase(t, 1), path.frame_phase(t, 2), center)
    # sampled paths: smooth the polar angle spectrally so the frame is band-limited and consistent
    raw = path.frame_phase(t, 0)
    trend = raw[0] + (raw[-1] - raw[0]) * (t - t[0]) / (t[-1] - t[0])
    rate = (raw[-1] - raw[0]) / (t[-1] - t[0])
    f0, f1, f2 = spectral((raw - trend)[:, None], 0.05)
    return _Frame(trend + f0[:, 0], rate + f1[:, 0], f2[:, 0], center)


def _choose_sign(T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tension and tangent with the tangent continuous in time: tau = sigma |T|, t = sigma T/|T|."""
    norm = np.linalg.norm(T, axis=1)
    ok = norm > 0
    # forward-fill directions where |T| = 0 exactly
    idx = np.where(ok, np.arange(T.shape[0]), 0)
    np.maximum.accumulate(idx, out=idx)
    first = int(np.argmax(ok)) if np.any(ok) else 0
    idx[~ok & (np.arange(T.shape[0]) < first)] = first
    direction = T[idx] / np.where(norm[idx] > 0, norm[idx], 1.0)[:, None]
    if not np.any(ok):
        direction[:] = (0.0, 0.0, 1.0)
    flips = np.ones(T.shape[0])
    flips[1:] = np.where(np.einsum("ki,ki->k", direction[1:], direction[:-1]) < 0, -1.0, 1.0)
    sigma = np.cumprod(flips) * (1.0 if direction[0, 2] >= 0 else -1.0)
    return sigma * norm, sigma[:, None] * direction


@dataclass
class _InverseGrid:
    """The time grid of one inverse: the output times inside a padded grid, with its spectral tools.

    Attributes
    ----------
    t_out : numpy.ndarray, shape (M,)
        The output times.
    t : numpy.ndarray, shape (N,)
        The padded grid (``t_out`` plus ``pad`` samples before and, unless causal, after).
    dt : float
        Sample spacing [s].
    pad : int
        Padding samples before the window.
    periodic : bool
        The grid is whole periods of a periodic path (FFT, no padding).
    spectral : SpectralDifferentiator or None
        The zero-phase differentiator (None for the causal scheme).
    frame : _Frame
        The path's rotating reference frame on the padded grid.
    """

    t_out: np.ndarray
    t: np.ndarray
    dt: float
    pad: int
    periodic: bool
    spectral: SpectralDifferentiator | None
    frame: _Frame

    @property
    def window(self) -> slice:
        """The output times within the padded grid."""
        return slice(self.pad, self.pad + self.t_out.size)


def _inverse_grid(path, t_s, method: str, padding_s: float | None, passband: float) -> _InverseGrid:
    """Output grid, padding (none on whole periods; before only for the causal scheme) and frame."""
    t_out = _time_grid(t_s)
    dt = float(t_out[1] - t_out[0])
    periodic = method == "spectral" and _is_whole_periods(path, t_out)
    if periodic:
        pad = 0
    else:
        pad = int(round((PADDING_S if padding_s is None else padding_s) / dt))
    pad_after = 0 if method == "causal" else pad
    t = t_out[0] + dt * np.arange(-pad, t_out.size + pad_after)
    spectral = SpectralDifferentiator(t.size, dt, periodic, passband) if method == "spectral" else None
    return _InverseGrid(t_out, t, dt, pad, periodic, spectral, _frame_on_grid(path, t, spectral))


@dataclass
class _LowPass:
    """How each level's low-pass frequency is chosen (see :func:`_cutoff`)."""

    fraction: float
    fixed_rad_s: float | None
    link_mass_kg: float
    link_length_m: float
    spectral: SpectralDifferentiator

    def frequency(self, tension_N: np.ndarray) -> float:
        """Low-pass frequency [rad/s] of a level with this tension history over the output window."""
        return _cutoff(
            tension_N, self.link_mass_kg, self.link_length_m, self.fraction, self.spectral, self.fixed_rad_s
        )


@dataclass
class _ChainHistory:
    """Every node's motion and every link's tension on the padded grid, filled from the drogue up.

    Node index j runs 0..n (node n the drogue), link index j - 1 for link j.
    """

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    tang: np.ndarray
    cutoffs: np.ndarray
    removed: np.ndarray
    request: np.ndarray
    violations: list[CableViolation] = field(default_factory=list)
    newton_iterations: int = 0

    @classmethod
    def empty(cls, samples: int, links: int) -> _ChainHistory:
        return cls(
            q=np.empty((samples, links + 1, 3)),
            v=np.empty((samples, links + 1, 3)),
            a=np.empty((samples, links + 1, 3)),
            tau=np.zeros((samples, links)),
            tang=np.zeros((samples, links, 3)),
            cutoffs=np.full(links, np.nan),
            removed=np.zeros(links),
            request=np.empty((samples, 3)),
        )


def _drogue_motion(path, grid: _InverseGrid, chain: _ChainHistory) -> None:
    """The drogue's position, velocity and acceleration: analytic, or differentiated like every level."""
    n = chain.tau.shape[1]
    t, spectral, frame = grid.t, grid.spectral, grid.frame
    chain.request = path.position(t)
    chain.q[:, n] = chain.request
    if path.is_analytic or spectral is None:
        chain.v[:, n] = path.velocity(t)
        chain.a[:, n] = path.acceleration(t)
    else:  # sampled path: differentiate the samples like every other level
        xi = frame.to_rotating(chain.request, translate=True)
        cut = min(0.8 * spectral.nyquist_rad_s, 2.0)
        chain.q[:, n], chain.v[:, n], chain.a[:, n] = frame.to_inertial(*spectral(xi, cut), translate=True)


def _level_tension(
    model: CableModel,
    chain: _ChainHistory,
    j: int,
    T_below: np.ndarray,
    guess_u: np.ndarray,
    tolerance: float,
) -> np.ndarray:
    """Tension force T_j (N, 3) of link j from node j's motion and the tension T_{j+1} below.

    Newton's method at every time, from the tangent `guess_u` (N, 3); counts its iterations.
    """
    rho, vrel = _air(model, chain.q[:, j, 2], chain.v[:, j])
    drogue_area, weight = _node_loads(model, j)
    # T_j = m_j a_j + T_{j+1} - f_j(t_j), with f_j = D(t_j) - m_j g z (+ the drogue's drag)
    rhs = model.masses_kg[j - 1] * chain.a[:, j] + T_below
    rhs[:, 2] += weight
    if drogue_area > 0.0:
        rhs -= _drogue_drag(model, rho, vrel)
    T, its = _solve_tension(*_drag_coefficients(model, rho), vrel, rhs, guess_u, tolerance)
    chain.newton_iterations += its
    return T


def _band_limit_request(
    path, grid: _InverseGrid, chain: _ChainHistory, T: np.ndarray, lowpass: _LowPass, band_tolerance_m: float
) -> bool:
    """Band-limit the drogue request at the drogue link's cut-off; True if the drogue's motion was replaced.

    It is replaced when band-limiting moves it by more than `band_tolerance_m` (reported as a
    ``band_limit`` violation) and always for sampled paths.
    """
    n = chain.tau.shape[1]
    window, frame = grid.window, grid.frame
    tau_n, _ = _choose_sign(T)
    cut = lowpass.frequency(tau_n[window])
    xi = frame.to_rotating(chain.request, translate=True)
    filt = frame.to_inertial(*grid.spectral(xi, cut), translate=True)
    dev = np.linalg.norm(filt[0] - chain.request, axis=1)
    if not (np.max(dev[window]) > band_tolerance_m or not path.is_analytic):
        return False
    chain.q[:, n], chain.v[:, n], chain.a[:, n] = filt
    bad = dev[window] > band_tolerance_m
    if np.any(bad):
        chain.violations.append(
            CableViolation("band_limit", None, grid.t_out[bad], float(dev[window].max()), grid.dt)
        )
    return True


def _node_above(
    grid: _InverseGrid, chain: _ChainHistory, j: int, u: np.ndarray, l: float, lowpass: _LowPass | None
) -> None:
    """Node j-1's motion from node j's and link j's tangent history u (N, 3).

    Spectral: the tangent is low-passed at the level's cut-off and differentiated twice, zero
    phase, in the rotating frame. Causal: the paper's backward differences of the new node's
    position history.
    """
    q, v, a = chain.q, chain.v, chain.a
    if grid.spectral is not None:
        cut = lowpass.frequency(chain.tau[grid.window, j - 1])
        chain.cutoffs[j - 1] = cut
        eta = grid.frame.to_rotating(u, translate=False)
        uf, ud, udd = grid.frame.to_inertial(*grid.spectral(eta, cut), translate=False)
        chain.removed[j - 1] = l * float(np.max(np.linalg.norm(uf - u, axis=1)[grid.window]))
        q[:, j - 1] = q[:, j] + l * uf
        v[:, j - 1] = v[:, j] + l * ud
        a[:, j - 1] = a[:, j] + l * udd
    else:
        q[:, j - 1] = q[:, j] + l * u
        v[:, j - 1], a[:, j - 1] = _causal_derivatives(q[:, j - 1], grid.dt)


def _level_diverged(chain: _ChainHistory, j: int) -> bool:
    """True when node j-1 came out non-finite or beyond :data:`DIVERGENCE_LIMIT_M`."""
    q, v, a = chain.q, chain.v, chain.a
    level_ok = (
        np.all(np.isfinite(q[:, j - 1]))
        and np.all(np.isfinite(v[:, j - 1]))
        and np.all(np.isfinite(a[:, j - 1]))
    )
    return bool(
        not level_ok
        or np.max(np.abs(q[:, j - 1] - q[:, j])) > DIVERGENCE_LIMIT_M
        or np.max(np.abs(a[:, j - 1])) > DIVERGENCE_LIMIT_M
    )


def _hang_straight_above(chain: _ChainHistory, j: int, l: float) -> None:
    """Keep the output finite after a divergence at level j: the rest hangs straight up from node j."""
    q, v, a = chain.q, chain.v, chain.a
    for k in range(j - 1, -1, -1):
        q[:, k] = q[:, k + 1] + (0.0, 0.0, l)
        v[:, k] = v[:, k + 1]
        a[:, k] = a[:, k + 1]
    for k in range(j - 1, -1, -1):
        chain.tau[:, k] = 0.0
        chain.tang[:, k] = (0.0, 0.0, 1.0)


def _trajectory(
    grid: _InverseGrid,
    chain: _ChainHistory,
    model: CableModel,
    method: str,
    min_tension_N: float,
    towplane_altitude_m: float | None,
) -> FlatnessTrajectory:
    """The output window of the chain's histories, with slack violations and the feasibility report."""
    window, t_out, dt = grid.window, grid.t_out, grid.dt
    n = model.links
    tw = chain.tau[window]
    for j in range(1, n + 1):
        bad = tw[:, j - 1] < min_tension_N
        if np.any(bad):
            chain.violations.append(CableViolation("slack", j, t_out[bad], float(tw[:, j - 1].min()), dt))
    force = -(chain.tau[:, 0:1] * chain.tang[:, 0])
    req_dev = float(np.max(np.linalg.norm(chain.q[window, n] - chain.request[window], axis=1)))
    report = FeasibilityReport(
        violations=chain.violations,
        min_tension_N=float(tw.min()),
        max_tension_N=float(tw.max()),
        request_deviation_max_m=req_dev,
        min_tension_link=int(np.unravel_index(np.argmin(tw), tw.shape)[1]) + 1,
    )
    return FlatnessTrajectory(
        time_s=t_out,
        positions_m=chain.q[window].copy(),
        velocities_m_s=chain.v[window].copy(),
        accelerations_m_s2=chain.a[window].copy(),
        tensions_N=tw.copy(),
        tangents=chain.tang[window].copy(),
        force_on_towplane_N=force[window].copy(),
        drogue_request_m=chain.request[window].copy(),
        cutoff_rad_s=chain.cutoffs,
        feasibility=report,
        method=method,
        periodic=grid.periodic,
        padding_s=grid.pad * dt,
        links=n,
        link_length_m=model.link_length_m,
        fft_count=grid.spectral.transforms if grid.spectral is not None else 0,
        newton_iterations=chain.newton_iterations,
        filter_removed_m=chain.removed,
        towplane_altitude_m=towplane_altitude_m,
    )


def invert(
    path,
    model: CableModel,
    t_s,
    *,
    method: str = "spectral",
    padding_s: float | None = None,
    towplane_altitude_m: float | None = None,
    cutoff_fraction: float = CUTOFF_FRACTION,
    passband: float = 0.5,
    cutoff_rad_s: float | None = None,
    band_tolerance_m: float = BAND_TOLERANCE_M,
    min_tension_N: float = 0.0,
    tolerance: float = NEWTON_TOLERANCE,
) -> FlatnessTrajectory:
    """The cable motion, tensions and towplane path that make the drogue follow `path`.

    Parameters
    ----------
    path : cosim.planning.paths.DroguePath
        The drogue command (flat output).
    model : CableModel
        The cable: its lumping, masses, force laws, atmosphere and wind are used as they are.
    t_s : numpy.ndarray or tuple
        Output times (uniform), or ``(t0, t1, dt)``.
    method : {"spectral", "causal"}
        ``spectral``: whole-history, zero-phase, band-limited differentiation (the project's
        inverse). ``causal``: the paper's backward differences, for comparison.
    padding_s : float, optional
        Steady-orbit padding before and after the window (default 120 s; none when the path is
        periodic and `t_s` covers whole periods; the causal scheme pads only before).
    towplane_altitude_m : float, optional
        If given, the tow point's largest altitude error from it is reported
        (:attr:`FlatnessTrajectory.towplane_altitude_error_m`); the tow altitude itself is
        implied by the drogue path.
    cutoff_fraction : float
        Fraction of each link's cut-off frequency 2 sqrt(tau/(m l)) kept by the low-pass (tau a
        low percentile of the link's tension over the window, m the link's own mass mu l).
    passband : float
        The low-pass is 1 below ``passband`` times its cut-off and rolls off (raised cosine) to 0
        at the cut-off.
    cutoff_rad_s : float, optional
        One fixed low-pass frequency for every link instead (useful in wind, where the drogue's
        record carries real content close to the lower links' cut-offs).
    band_tolerance_m : float
        The drogue request is band-limited at the last link's cut-off; if that moves it by more
        than this the band-limited path is used and the change reported as infeasible.
    min_tension_N : float
        Tensions below this are reported as slack violations.
    tolerance : float
        Relative tolerance of the tension fixed point.

    Returns
    -------
    FlatnessTrajectory
        Never contains NaN; infeasibility is reported in ``feasibility``.
    """
    if method not in ("spectral", "causal"):
        raise ValueError(f"method must be 'spectral' or 'causal', not {method!r}")
    grid = _inverse_grid(path, t_s, method, padding_s, passband)
    n = model.links
    l = model.link_length_m
    lowpass = None
    if grid.spectral is not None:
        link_mass = model.cable.linear_density_kg_m * l
        lowpass = _LowPass(cutoff_fraction, cutoff_rad_s, link_mass, l, grid.spectral)
    chain = _ChainHistory.empty(grid.t.size, n)
    _drogue_motion(path, grid, chain)
    T_below = np.zeros((grid.t.size, 3))
    guess_u = np.tile([0.0, 0.0, 1.0], (grid.t.size, 1))
    for j in range(n, 0, -1):
        T = _level_tension(model, chain, j, T_below, guess_u, tolerance)
        if j == n and lowpass is not None:
            # band-limit the request itself at the drogue link's cut-off; re-solve if it changed
            if _band_limit_request(path, grid, chain, T, lowpass, band_tolerance_m):
                T = _level_tension(model, chain, j, T_below, guess_u, tolerance)
        chain.tau[:, j - 1], u = _choose_sign(T)
        chain.tang[:, j - 1] = u
        _node_above(grid, chain, j, u, l, lowpass)
        T_below = T
        guess_u = u
        if _level_diverged(chain, j):
            _hang_straight_above(chain, j, l)
            chain.violations.append(CableViolation("diverged", j, grid.t_out.copy(), float(j), grid.dt))
            break
    return _trajectory(grid, chain, model, method, min_tension_N, towplane_altitude_m)


def _cutoff(
    tau: np.ndarray,
    mass: float,
    l: float,
    fraction: float,
    spectral: SpectralDifferentiator,
    fixed: float | None = None,
) -> float:
    """Low-pass frequency of a level: `fraction` of 2 sqrt(tau_low/(m l)), below 0.8 Nyquist.

    `tau` is the level's tension over the output window (the padding is not used).
    """
    if fixed is not None:
        return min(fixed, 0.8 * spectral.nyquist_rad_s)
    # a robust low tension: the 10th percentile, but not below a quarter of the median (where a
    # link goes slack the plan is infeasible anyway and is reported as such)
    tau_ref = max(float(np.percentile(tau, 10.0)), 0.25 * float(np.median(np.abs(tau))), 1e-9)
    return min(fraction * float(link_cutoff_rad_s(tau_ref, mass, l)), 0.8 * spectral.nyquist_rad_s)


def cutoff_frequencies(model: CableModel, tensions_N: np.ndarray) -> np.ndarray:
    """The links' cut-off frequencies 2 sqrt(tau_j/(m_j l)) [rad/s] for tensions (n,)."""
    return link_cutoff_rad_s(np.maximum(tensions_N, 0.0), model.masses_kg, model.link_length_m)


# ---------------------------------------------------------------------------------------- closed form


def closed_form_coefficients(links: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The paper's recursive coefficients a^k_i and b^k_i (equal masses, no drag), k = 1..links.

    With eps = l/g and r_k the node k links above the drogue (r_0 the drogue)::

        r_k = r_0 + k l z + sum_{i=1..k} a^k_i eps^i r_0^(2i)                      (eq. 4)
        T_k = k m g z + k m r_0'' + m sum_{i=1..k-1} b^k_i eps^i r_0^(2i+2)         (eq. 5)

    from T_k = m sum_{i<k} (r_i'' + g z), |T_k| ~ k m g and r_k = r_{k-1} + l T_k/|T_k|, so that
    b^k_i = sum_{j<k} a^j_i and a^k_i = a^{k-1}_i + [i = 1] + b^k_{i-1}/k. (The extracted text
    of the paper lost digits; this is our derivation of the same structure. The paper indexes b
    with one mass fewer.)

    Returns
    -------
    a, b : list of numpy.ndarray
        ``a[k-1][i-1]`` = a^k_i (length k); ``b[k-1][i-1]`` = b^k_i (length k, last entry 0).
    """
    a: list[np.ndarray] = []
    b: list[np.ndarray] = []
    for k in range(1, links + 1):
        bk = np.zeros(k)
        for prev in a:
            bk[: prev.size] += prev
        ak = np.zeros(k)
        if a:
            ak[: a[-1].size] = a[-1]
        ak[0] += 1.0
        ak[1:] += bk[:-1] / k
        a.append(ak)
        b.append(bk)
    return a, b


def closed_form_inverse(path, model: CableModel, t_s) -> dict[str, np.ndarray]:
    """The paper's drag-free closed form: node positions and top tension from drogue derivatives.

    Linearised in the tension (|T_k| = M_k g, M_k the mass below link k) and without drag. With
    node masses m_i this is::

        r_k = r_{k-1} + l z + (l / (M_k g)) sum_{i<k} m_i r_i''

    which for equal masses reduces to the coefficients of :func:`closed_form_coefficients`;
    here it is evaluated for the model's own masses (the drogue adds to the last node). Each
    r_k is a linear combination of r_0 and its even derivatives, evaluated from the path's
    analytic derivatives (order 2n for the tow point).

    Returns
    -------
    dict
        ``positions_m`` (N, n + 1, 3) node 0 (tow point) .. n (drogue), ``top_tension_force_N``
        (N, 3) the force T_1 of the top link (the towplane feels minus this).
    """
    t = _time_grid(t_s)
    n = model.links
    l = model.link_length_m
    g = model.gravity
    masses = model.masses_kg[::-1]  # from the drogue up: masses[i] is node r_i
    # coefficient matrices: r_k = r0 + k l z + sum_i A[k, i] eps_i r0^(2i), eps_i = (l/g)^i folded in
    A = np.zeros((n + 1, n + 2))  # A[k, i]: coefficient of r0^(2i) in r_k (i = 0 is r0 itself)
    A[0, 0] = 1.0
    acc_sum = np.zeros(n + 2)  # sum_{i<k} m_i r_i'' as coefficients of r0^(2i)
    mass_sum = 0.0
    for k in range(1, n + 1):
        shifted = np.zeros(n + 2)
        shifted[1:] = A[k - 1, :-1]  # r_{k-1}'' : each r0^(2i) -> r0^(2i+2)
        acc_sum += masses[k - 1] * shifted
        mass_sum += masses[k - 1]
        A[k] = A[k - 1] + (l / (mass_sum * g)) * acc_sum
    derivs = np.stack([path.derivative(t, 2 * i) for i in range(n + 2)])  # (n+2, N, 3)
    pos = np.einsum("ki,itc->tkc", A, derivs)
    pos[:, :, 2] += l * np.arange(n + 1)[None, :]
    # horizontal: A carries r0; vertical: the path's z plus k l (derivative terms act on z too)
    total = mass_sum * g * np.array([0.0, 0.0, 1.0])[None, :] + np.einsum("i,itc->tc", acc_sum, derivs)
    return {"positions_m": pos[:, ::-1].copy(), "top_tension_force_N": total}


__all__ = [
    "FeasibilityReport",
    "FlatnessTrajectory",
    "HermiteTrajectory",
    "SpectralDifferentiator",
    "CableViolation",
    "closed_form_coefficients",
    "closed_form_inverse",
    "cutoff_frequencies",
    "invert",
    "node_external_forces",
]
