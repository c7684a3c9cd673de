"""The flatness inverse itself: from the drogue up, one level (link tension, node above) at a time."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cosim.physics.cable import CableModel
from cosim.planning.flatness.defaults import (
    BAND_TOLERANCE_M,
    CUTOFF_FRACTION,
    DIVERGENCE_LIMIT_M,
    NEWTON_TOLERANCE,
)
from cosim.planning.flatness.forces import (
    _air,
    _drag_coefficients,
    _drogue_drag,
    _node_loads,
    _solve_tension,
    below_link_drag,
)
from cosim.planning.flatness.grid import _inverse_grid, _InverseGrid
from cosim.planning.flatness.lowpass import _LowPass
from cosim.planning.flatness.results import CableViolation, FeasibilityReport, FlatnessTrajectory
from cosim.planning.flatness.spectral import _causal_derivatives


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
    Node j's force depends on the link being solved through its share s of that link's drag (a
    fixed point), and with the split lumping also on the link below (1 - s of its drag, with
    t_{j+1} known: on the right-hand side).
    """
    rho, vrel = _air(model, chain.q[:, j, 2], chain.v[:, j])
    drogue_area, weight = _node_loads(model, j)
    # T_j = m_j a_j + T_{j+1} - f_j(t_j), f_j = s D(t_j) + (1 - s) D(t_{j+1}) - m_j g z (+ drogue drag)
    rhs = model.masses_kg[j - 1] * chain.a[:, j] + T_below
    rhs[:, 2] += weight
    if drogue_area > 0.0:
        rhs -= _drogue_drag(model, rho, vrel)
    if j < model.links:
        rhs -= below_link_drag(model, rho, vrel, chain.tang[:, j])
    share = model.cable.lower_share
    T, its = _solve_tension(*_drag_coefficients(model, rho, share), vrel, rhs, guess_u, tolerance)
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
    # -tau_1 t_1 and the part of link 1 at the tow point (split lumping): node 1 one unit below along t_1
    top = chain.q[:, 0]
    first = top - chain.tang[:, 0]
    force = model.force_on_towplane(top, chain.v[:, 0], chain.a[:, 0], first, chain.tau[:, 0])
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
