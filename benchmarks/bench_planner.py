"""Cost of one constrained wind plan, and the bank-limit trade-off curve (issue 5).

The baseline 20-link cable, the paper's 10 m / 32 s drogue circle, a uniform wind. For each
bank limit, :func:`cosim.planning.wind_planner.wind_plan` finds the drogue path nearest the circle whose
towplane path keeps the bank and airspeed limits; the plain orbit (the towplane flying its calm
circle in the wind) is the reference. Prints markdown.

Usage: ``python benchmarks/bench_planner.py [--wind 0.5] [--harmonics 3] [--dt 0.2]
[--banks 45,42,40,38,36]``
"""

from __future__ import annotations

import argparse
import math
import time

from cosim.physics.atmosphere import WindField
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters
from cosim.planning.limits import Limits
from cosim.planning.paths import Circle
from cosim.planning.wind_planner import bank_tradeoff, plain_orbit_deviation, wind_plan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--wind", type=float, default=0.5, help="uniform east wind [m/s]")
    parser.add_argument("--harmonics", type=int, default=3)
    parser.add_argument("--dt", type=float, default=0.2)
    parser.add_argument("--banks", default="45,42,40,38,36", help="bank limits [deg]")
    args = parser.parse_args()
    wind = WindField("uniform", east_m_s=args.wind)
    model = CableModel(CableParameters(), DrogueParameters(), wind=wind)
    circle = Circle(radius_m=9.973, period_s=32.0, altitude_m=306.36)
    limits = Limits(min_airspeed_m_s=28.0, max_airspeed_m_s=60.0)

    t0 = time.perf_counter()
    plain = plain_orbit_deviation(model, circle)
    t_plain = time.perf_counter() - t0
    t0 = time.perf_counter()
    one = wind_plan(
        model, circle, Limits(max_bank_rad=math.radians(40.0)), harmonics=args.harmonics, dt_s=args.dt
    )
    t_one = time.perf_counter() - t0
    print(f"uniform wind {args.wind} m/s, {args.harmonics} harmonics, dt {args.dt} s, 20-link cable\n")
    print("| what | drogue deviation RMS [m] | max [m] | inverses | wall [s] |")
    print("|---|---:|---:|---:|---:|")
    print(f"| plain orbit (forward model, settled) | {plain['deviation_rms_m']:.3f} "
          f"| {plain['deviation_max_m']:.3f} | - | {t_plain:.1f} |")  # fmt: skip
    verdict = "feasible" if one.success else "NOT feasible"
    print(f"| wind plan, bank <= 40 deg ({verdict}) | {one.deviation_rms_m:.4f} "
          f"| {one.deviation_max_m:.4f} | {one.evaluations} | {t_one:.1f} |")  # fmt: skip

    banks = [math.radians(float(b)) for b in args.banks.split(",")]
    t0 = time.perf_counter()
    rows = bank_tradeoff(model, circle, limits, banks, harmonics=args.harmonics, dt_s=args.dt)
    t_curve = time.perf_counter() - t0
    print(f"\ntrade-off: bank limit against drogue error ({t_curve:.1f} s in all)\n")
    print("| bank limit [deg] | deviation RMS [m] | max [m] | max bank [deg] | airspeed [m/s] | feasible |")
    print("|---:|---:|---:|---:|---:|---|")
    for r in rows:
        print(
            f"| {r['bank_limit_deg']:.0f} | {r['deviation_rms_m']:.4f} | {r['deviation_max_m']:.4f} "
            f"| {r['max_bank_deg']:.2f} | {r['min_airspeed_m_s']:.1f}-{r['max_airspeed_m_s']:.1f} "
            f"| {'yes' if r['feasible'] else 'NO'} |"
        )


if __name__ == "__main__":
    main()
