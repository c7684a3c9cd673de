"""Where the user waits: a coupled frame against a bare JSBSim frame, and the set-up of ``cosim run``.

All in one process (the ratios are measured within one run; the machine is shared), each part
repeated (``--repeats``, default 3) and reported as min / median / max:

- **Frame ratio.** The default scenario built as ``cosim run`` builds it, warmed up for 1 s, then
  flown for ``--duration`` seconds; right after each coupled run, a twin of its JSBSim model
  (same trim, same tow force) is stepped bare for as many frames (trimmed controls and the tow
  force held). coupled / bare per
  frame is computed per repeat. Targets (issue 12): <= 4, goal 3.
- **Per-frame parts** of the coupled loop, timed on the live simulation after the runs. The
  compiled frame (what the coupled loop runs, :mod:`cosim.coupling.frame_kernel`): the whole
  frame without the loop's output samples, JSBSim's ``run()``, the 20 property reads, the
  compiled call (read-out, cable, force, law) and the seven property writes. The reference
  path's parts (the Python objects, ``CoSimulation(frames="reference")``): the frame's reads and
  hitch kinematics, the autopilot's update (also on the law's plain-Python reference path), the
  control and tow-force writes, the cable's host step at n = 20 (``bench_cable.py``'s orbit).
- **Set-up share of the default** ``cosim run`` on a warm start: the command is run once to warm
  the caches (design cache, numba's, matplotlib's), then ``--repeats`` times as a user runs it
  (a new process, ``cosim run --quiet``, default scenario); its ``summary.json`` says how long the
  flight and the report took (``timing_s``), the rest of the wall time is set-up (interpreter and
  imports, planning, trim, design, cable state). Target: set-up <= 50 % (goal: the whole run
  under 2 s).

Usage: ``python benchmarks/bench_cosim.py [--duration S] [--repeats N] [--json FILE]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_cable import time_steps  # noqa: E402

from cosim.app.run_job import build_simulation, plan_orbit  # noqa: E402
from cosim.app.scenario import load_scenario  # noqa: E402
from cosim.flight import autopilot_law  # noqa: E402


def frame_ratio(duration_s: float, repeats: int) -> tuple[list[dict], object]:
    """Coupled and bare microseconds per frame, `repeats` times in a row; and the simulation."""
    scenario = load_scenario(None)
    plan = plan_orbit(scenario)
    co, _ = build_simulation(scenario, plan, host="jsbsim")
    co.run(1.0)  # warm-up outside the timing
    # the bare frames on a twin (same trim and tow force): stepping the coupled one alone would
    # move its towplane away from its cable
    fdm = build_simulation(scenario, plan, host="jsbsim")[0].host.towplane.fdm
    rows = []
    for _ in range(repeats):
        result = co.run(duration_s)
        steps = result.steps
        start = time.perf_counter()
        for _ in range(steps):
            fdm.run()
        bare_s = time.perf_counter() - start
        coupled_us, bare_us = 1e6 * result.wall_time_s / steps, 1e6 * bare_s / steps
        rows.append({"coupled_us": coupled_us, "bare_us": bare_us, "ratio": coupled_us / bare_us,
                     "status": str(result.status)})  # fmt: skip
    return rows, co


def _per_call_us(function, calls: int = 3000) -> float:
    function()
    start = time.perf_counter()
    for _ in range(calls):
        function()
    return 1e6 * (time.perf_counter() - start) / calls


def compiled_frame_parts(co, frames: int = 1200) -> dict[str, float]:
    """Microseconds per frame of the compiled frame and its parts, flying on for `frames` frames."""
    compiled = co._compiled_frames(compensate=True)
    compiled.start(frames, frames + 1, co._force)  # no output sample in between
    start = time.perf_counter()
    for _ in range(frames):
        compiled.frame()
    whole = 1e6 * (time.perf_counter() - start) / frames
    compiled.sync()
    io = co.host.towplane.frame_io()
    setter = io.control_setters[0]
    value = co.host.towplane.controls.throttle

    def writes():
        for _ in range(7):
            setter(value)

    run, reads, written = _per_call_us(io.run), _per_call_us(io.read), _per_call_us(writes)
    # the compiled call is what is left (calling it alone would step the cable without the towplane)
    return {
        "compiled_frame": whole,
        "  jsbsim_run": run,
        "  property_reads (20)": reads,
        "  compiled_call": whole - run - reads - written,
        "  property_writes (7)": written,
    }


def frame_parts(co) -> dict[str, float]:
    """Microseconds per call of each part of a coupled frame (on the live simulation)."""
    host = co.host
    towplane, autopilot = host.towplane, host.autopilot
    clock = [host.time_s]

    def update():
        clock[0] += host.dt_s
        return autopilot.update(clock[0])

    controls = update()
    force = co.cable.tow_force_N.copy()
    parts = compiled_frame_parts(co)
    parts |= {
        "reference path:": math.nan,
        "frame_read_and_hitch": _per_call_us(towplane._read_frame),
        "autopilot_update": _per_call_us(update),
        "control_write": _per_call_us(lambda: towplane.set_controls(controls)),
        "tow_force_write": _per_call_us(lambda: towplane.set_tow_force(force)),
    }
    compiled = getattr(autopilot, "_law", None)
    if compiled is not None:  # the same update on the law's plain-Python reference path
        autopilot._law = autopilot_law.REFERENCE
        parts["autopilot_update_reference_law"] = _per_call_us(update, 1000)
        autopilot._law = compiled
    parts["cable_step_n20"] = time_steps(20, steps=3000, repeats=3)[0]
    return parts


def end_to_end(repeats: int) -> list[dict]:
    """Wall time of the default ``cosim run`` in a new process and its parts (warm caches)."""
    command = [sys.executable, "-m", "cosim.app.cli", "run", "--quiet"]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeats + 1):
            out = Path(tmp) / f"run{i}"
            start = time.perf_counter()
            subprocess.run([*command, "-o", str(out)], check=True, capture_output=True, env=os.environ.copy())
            wall = time.perf_counter() - start
            if i == 0:
                continue  # warms the design cache, numba's and matplotlib's
            timing = json.loads((out / "summary.json").read_text())["timing_s"]
            setup = wall - timing["flight"] - timing["report"]
            rows.append({"wall_s": wall, "setup_s": setup, "flight_s": timing["flight"],
                         "report_s": timing["report"], "setup_share": setup / wall})  # fmt: skip
    return rows


def _spread(values: list[float]) -> str:
    return f"{min(values):.3g} / {statistics.median(values):.3g} / {max(values):.3g}"


def main(argv: list[str] | None = None) -> dict:
    """Run the three measurements and print them (min / median / max over the repeats)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=30.0, help="simulated seconds per coupled run")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", type=Path, default=None, help="also write the results here")
    args = parser.parse_args(argv)
    print(f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {platform.machine()}, "
          f"{os.cpu_count()} cores, python {platform.python_version()}")  # fmt: skip
    frames, co = frame_ratio(args.duration, args.repeats)
    parts = frame_parts(co)
    runs = end_to_end(args.repeats)
    print(f"coupled frame [us]        {_spread([r['coupled_us'] for r in frames])}")
    print(f"bare JSBSim frame [us]    {_spread([r['bare_us'] for r in frames])}")
    print(f"coupled / bare            {_spread([r['ratio'] for r in frames])}   (target <= 4, goal 3)")
    for name, us in parts.items():
        print(f"  {name:30s}" + ("" if math.isnan(us) else f"{us:7.2f} us"))
    print(f"cosim run, wall [s]       {_spread([r['wall_s'] for r in runs])}")
    for key in ("setup_s", "flight_s", "report_s"):
        print(f"  {key:24s}{_spread([r[key] for r in runs])}")
    print(f"set-up share              {_spread([r['setup_share'] for r in runs])}   (target <= 0.5)")
    result = {"frames": frames, "parts_us": parts, "runs": runs}
    if args.json is not None:
        args.json.write_text(json.dumps(result, indent=1))
    return result


if __name__ == "__main__":
    main()
