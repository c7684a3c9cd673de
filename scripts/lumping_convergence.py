"""What the paper's lumping did to its numbers: both lumpings against the continuum (issue 21).

Three questions, each answered with n = 20, 40, 80 links and both lumpings (``paper``: each
link's mass and drag at its lower node; ``split``: half at each end), against the continuum
(the arclength ODE):

1. the drogue radius under the 178.25 m, 32 s towplane orbit at a constant density of
   0.957 kg/m^3 (the issue's independent check: continuum 12.751 m);
2. the same under ISA at 2500 m (the paper's baseline, 35 m/s: the default job's orbit);
3. the inverse question: the towplane orbit for the paper's 10 m drogue circle at 32 s (ISA),
   and the airspeed it asks for.

    python scripts/lumping_convergence.py          # about 15 s of CPU

Prints Markdown tables (the README's, under "The cable's discretisation").
"""

from __future__ import annotations

import math

from cosim.physics.atmosphere import Atmosphere
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters
from cosim.physics.equilibrium import (
    continuum_from_drogue,
    lumped_from_drogue,
    nearest_orbit_solution,
    solve_orbit,
)
from cosim.planning.paths import equilibrium_at_airspeed

RADIUS_M, PERIOD_S, ALTITUDE_M = 178.25, 32.0, 2500.0
SPEED_M_S = 2 * math.pi * RADIUS_M / PERIOD_S
LINKS = (20, 40, 80)
LUMPINGS = ("paper", "split")


def drogue_radius_table(atmosphere: Atmosphere, title: str) -> list[str]:
    """The drogue radius under the 178.25 m, 32 s orbit, both lumpings against the continuum."""
    drogue = DrogueParameters()
    (continuum,) = solve_orbit((CableParameters(), drogue, atmosphere), SPEED_M_S, RADIUS_M, ALTITUDE_M,
                               kind="continuum", scan_points=12, max_drogue_radius_m=30.0)  # fmt: skip
    exact = continuum.drogue_radius_m
    lines = [f"{title}: continuum drogue radius {exact:.3f} m", "", "| n | paper lumping | split lumping |",
             "|---|---|---|"]  # fmt: skip
    for n in LINKS:
        cells = []
        for lumping in LUMPINGS:
            model = CableModel(CableParameters(links=n, lumping=lumping), drogue, atmosphere)
            r = nearest_orbit_solution(model, SPEED_M_S, RADIUS_M, ALTITUDE_M, exact).drogue_radius_m
            cells.append(f"{r:.3f} m ({100 * (r / exact - 1):+.2f} %)")
        lines.append(f"| {n} | {cells[0]} | {cells[1]} |")
    return lines


def inverse_table() -> list[str]:
    """The towplane orbit for a 10 m drogue circle at 32 s (ISA)."""
    drogue, omega = DrogueParameters(), 2 * math.pi / PERIOD_S
    continuum = continuum_from_drogue(CableParameters(), drogue, Atmosphere(), 10.0, omega, ALTITUDE_M)
    exact = continuum.towplane_radius_m
    lines = [f"towplane orbit for the 10 m / 32 s drogue circle (ISA): continuum {exact:.1f} m at "
             f"{continuum.towplane_airspeed_m_s:.1f} m/s", "", "| n | paper lumping | split lumping |",
             "|---|---|---|"]  # fmt: skip
    for n in LINKS:
        cells = []
        for lumping in LUMPINGS:
            model = CableModel(CableParameters(links=n, lumping=lumping), drogue)
            sol = lumped_from_drogue(model, 10.0, omega, ALTITUDE_M)
            cells.append(f"{sol.towplane_radius_m:.1f} m at {sol.towplane_airspeed_m_s:.1f} m/s")
        lines.append(f"| {n} | {cells[0]} | {cells[1]} |")
    # the paper's configuration: the 20-link paper-lumping drogue circle at 35 m/s
    model = CableModel(CableParameters(lumping="paper"), drogue)
    paper = equilibrium_at_airspeed(model, 10.0, 35.0, ALTITUDE_M)
    lines += ["", f"(the paper's 20-link lumping puts the 10 m circle under a "
              f"{paper.towplane_radius_m:.1f} m orbit at 35 m/s, {paper.period_s:.1f} s)"]  # fmt: skip
    return lines


def main() -> None:
    """Print the three tables."""
    blocks = [
        drogue_radius_table(Atmosphere("constant", 0.957), "constant density 0.957 kg/m^3, 178.25 m, 32 s"),
        drogue_radius_table(Atmosphere(), "ISA at 2500 m, 178.25 m orbit, 32 s (the default job)"),
        inverse_table(),
    ]
    print("\n\n".join("\n".join(b) for b in blocks))


if __name__ == "__main__":
    main()
