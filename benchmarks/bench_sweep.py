"""Sweep throughput with 1 and 2 local worker processes, and the parallel efficiency.

Runs real ``equilibrium`` cases (the baseline 20-link cable, towplane orbits of 160-300 m at
35 m/s) through :class:`cosim.app.sweep_job.LocalBackend` (whose workers run
:func:`cosim.app.sweep_job.run_case`), the code path of ``cosim sweep``. Each worker is warmed
up first (process start and numba compilation are paid once per worker and reported
separately), then `--cases` cases are timed, with the share of the workers' wall time they spent
computing (CPU use). A second table gives the end-to-end ``sweep_job`` time, start-up included.

Usage: ``python benchmarks/bench_sweep.py [--cases 24] [--max-workers 2]``. Prints markdown.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from cosim.app.sweep_job import LocalBackend, load_sweep, sweep_job


def sweep_text(cases: int) -> str:
    radii = [160.0 + 140.0 * i / max(cases - 1, 1) for i in range(cases)]
    return (
        'name = "bench"\nscenario = "paper_orbit.toml"\nmode = "equilibrium"\n'
        f'[grid]\n"towplane.orbit_radius_m" = {radii!r}\n'
    )


def timed_backend(sweep_file: Path, out: Path, workers: int) -> tuple[float, float, int, float]:
    """(warm-up s, timed s, failures, CPU s of the cases) for all cases on `workers` processes."""
    specs = load_sweep(sweep_file).specs(out)
    backend = LocalBackend(workers)
    try:
        t0 = time.perf_counter()
        for i in range(2 * workers):
            backend.submit(specs[i % len(specs)])
        for _ in backend.results():
            pass
        t1 = time.perf_counter()
        for s in specs:
            backend.submit(s)
        rows = [outcome.row or {"status": "error", "cpu_s": 0.0} for outcome in backend.results()]
        t2 = time.perf_counter()
    finally:
        backend.close()
    failures = sum(r["status"] != "ok" for r in rows)
    return t1 - t0, t2 - t1, failures, sum(r["cpu_s"] for r in rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=24)
    parser.add_argument("--max-workers", type=int, default=2)
    args = parser.parse_args()
    counts = list(range(1, args.max_workers + 1))
    load_before = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    with tempfile.TemporaryDirectory() as tmp:
        sweep_file = Path(tmp) / "bench.toml"
        sweep_file.write_text(sweep_text(args.cases))
        rows = []
        for w in counts:
            rows.append((w, *timed_backend(sweep_file, Path(tmp) / f"b{w}", w)))
        ends = []
        for w in counts:
            t0 = time.perf_counter()
            result = sweep_job(sweep_file, output=Path(tmp) / f"s{w}", workers=w, progress=False)
            ends.append((w, time.perf_counter() - t0, result.payload["status"]["ok"]))

    base = rows[0][2]
    cores = os.cpu_count()
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"sweep throughput: {args.cases} equilibrium cases (20-link baseline cable), {cores} cores")
    print(f"(load average before the last run: {load_before}; now {load}: other work on the machine")
    print("competes for the cores and lowers the measured speed-up)\n")
    print("| workers | warm-up [s] | timed [s] | cases/s | speed-up | efficiency | CPU use | failed |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    for w, warm, elapsed, failures, cpu in rows:
        speedup = base / elapsed
        print(
            f"| {w} | {warm:.1f} | {elapsed:.2f} | {args.cases / elapsed:.2f} | {speedup:.2f}x "
            f"| {100 * speedup / w:.0f} % | {100 * cpu / (w * elapsed):.0f} % | {failures} |"
        )
    print("\nCPU use: the cases' CPU time over workers x wall time; below 100 % the workers waited for")
    print("a core (other processes) or for work (scheduling overhead).")
    print("\nend to end (`sweep_job`, process start-up and compilation included):\n")
    print("| workers | wall [s] | ok cases |")
    print("|---:|---:|---:|")
    for w, wall, ok in ends:
        print(f"| {w} | {wall:.1f} | {ok} |")


if __name__ == "__main__":
    main()
