"""The ``cosim`` command line: ``equilibrium``, ``plan``, ``run``, ``animate`` and ``sweep``.

Exit codes (docs/architecture.md section 6): 0 success; 2 bad input (one line on stderr, no traceback);
1 internal failure, a run that stopped early or a sweep with failed cases; 130 interrupted
(Ctrl-C or SIGTERM: what was computed is kept). ``--json`` prints one strict JSON object on stdout; logs and
progress go to stderr. Set ``COSIM_DEBUG=1`` to see the traceback of an internal failure.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import traceback
from collections.abc import Sequence
from pathlib import Path

from cosim import __version__
from cosim.app.animate_job import FORMATS, animate_job
from cosim.app.equilibrium_job import equilibrium_job
from cosim.app.output import JobResult, to_json
from cosim.app.plan_job import plan_job
from cosim.app.run_job import run_job
from cosim.app.scenario import load_scenario
from cosim.app.sweep_job import sweep_job
from cosim.errors import EXIT_INTERRUPTED, InputError
from cosim.flight.design_cache import FRESH_DESIGN_ENV
from cosim.flight.design_verdict import DesignRejectedError

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as bad input (exit 2, one line)."""

    def error(self, message: str) -> None:  # noqa: D401 - argparse API
        command = self.prog.split(" ", 1)[1] if " " in self.prog else ""
        raise InputError(f"{command}: {message}" if command else message)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``cosim`` command."""
    parser = _Parser(prog="cosim", description="Towed-cable co-simulation (SI units, ENU frame).")
    parser.add_argument("--version", action="version", version=f"cosim {__version__}")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)

    def overrides(p: argparse.ArgumentParser, what: str) -> None:
        p.add_argument(
            "--set",
            dest="overrides",
            action="append",
            default=[],
            metavar="TABLE.KEY=VALUE",
            help=f"override a scenario key {what} (repeatable)",
        )
        p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
        p.add_argument("-o", "--output", type=Path, default=None, help="output directory")

    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument(
            "scenario",
            nargs="?",
            default=None,
            help="scenario TOML file (default: scenarios/paper_orbit.toml, the paper's towplane orbit)",
        )
        overrides(p, "")

    eq = sub.add_parser("equilibrium", help="relative equilibria of the towplane's nominal orbit")
    common(eq)
    eq.add_argument("--model", choices=("lumped", "continuum"), default="lumped")
    eq.add_argument(
        "--drogue-radius",
        type=float,
        default=None,
        metavar="R_M",
        help="give the towplane orbit for this drogue radius [m] at the path's period",
    )
    eq.add_argument("--plot", action="store_true", help="draw the cable shape (side and top views)")

    plan = sub.add_parser("plan", help="plan the towplane path for the drogue command (flatness)")
    common(plan)
    plan.add_argument("--strict", action="store_true", help="exit 2 if the plan is infeasible")

    run = sub.add_parser("run", help="fly the JSBSim towplane with the cable (the main job)")
    common(run)
    run.add_argument("--strict", action="store_true", help="exit 2 if the plan is infeasible")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument(
        "--fresh-design",
        action="store_true",
        help=f"design the autopilot afresh instead of using the design cache (as {FRESH_DESIGN_ENV}=1)",
    )
    run.add_argument(
        "--plan",
        dest="plan_dir",
        type=Path,
        default=None,
        metavar="DIR",
        help="fly the plan folder of an earlier `cosim plan` instead of planning again",
    )

    animate = sub.add_parser("animate", help="cable animation (GIF or MP4) of a run folder")
    animate.add_argument("run_dir", type=Path, help="a folder written by `cosim run`")
    animate.add_argument(
        "-o", "--output", type=Path, default=None, help="file to write (default RUN_DIR/cable.gif)"
    )
    animate.add_argument(
        "--format", dest="fmt", choices=FORMATS, default=None, help="gif (Pillow) or mp4 (ffmpeg)"
    )
    animate.add_argument("--fps", type=float, default=10.0, help="frames per second (default 10)")
    animate.add_argument("--every", type=int, default=1, help="use every N-th cable shape (default 1)")
    animate.add_argument("--json", action="store_true", help="print one JSON object on stdout")

    sweep = sub.add_parser("sweep", help="parameter sweep over scenario keys")
    sweep.add_argument("sweep_file", type=Path, help="sweep TOML file")
    overrides(sweep, "in every case (before the sweep's own)")
    sweep.add_argument("--workers", type=int, default=None, help="local worker processes (default: cores)")
    sweep.add_argument(
        "--force-workers", action="store_true", help="allow more --workers than the machine has cores"
    )
    sweep.add_argument("--scheduler", default=None, help="address of a Dask distributed scheduler")
    sweep.add_argument(
        "--retry-failed", action="store_true", help="compute the cases that failed (invalid, error) again"
    )
    sweep.add_argument("--quiet", action="store_true", help="no progress bar")
    return parser


#: How many SIGINT / SIGTERM this process has received.
_SIGNALS = {"received": 0}


def _terminate(signum, frame) -> None:  # noqa: ARG001 - signal handler API
    """The first SIGTERM or Ctrl-C ends a job: what was computed is written, status ``interrupted``.

    Any later one arrives during that clean-up and is ignored (said once on stderr), so that a
    second signal cannot lose ``summary.json``; SIGKILL still ends the process at once.
    """
    _SIGNALS["received"] += 1
    if _SIGNALS["received"] == 1:
        raise KeyboardInterrupt
    if _SIGNALS["received"] == 2:
        sys.stderr.write("\ncosim: interrupted; writing what was computed (SIGKILL stops at once)\n")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    if argv is None:  # the command itself (not a call from Python): SIGTERM interrupts like Ctrl-C
        signal.signal(signal.SIGTERM, _terminate)
        signal.signal(signal.SIGINT, _terminate)
    try:
        parser = build_parser()
        if not args_list:
            args_list = ["run"]
        args = parser.parse_args(args_list)
        if args.command is None:
            parser.print_help(sys.stderr)
            return EXIT_BAD_INPUT
        result = _dispatch(args)
    except InputError as exc:
        sys.stderr.write(f"cosim: error: {_one_line(exc)}\n")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        sys.stderr.write("\ncosim: interrupted\n")
        if argv is None:  # what was computed is written: end now, not after the teardown
            _exit_now(EXIT_INTERRUPTED)
        return EXIT_INTERRUPTED
    except DesignRejectedError as exc:  # not the user's input, nor a bug to trace: the design's verdict
        sys.stderr.write(f"cosim: {_one_line(exc)}\n")
        return EXIT_INTERNAL
    except Exception as exc:  # internal failure: one line, traceback on request
        if os.environ.get("COSIM_DEBUG", "").strip().lower() not in ("", "0", "no", "false", "off"):
            traceback.print_exc()
        sys.stderr.write(f"cosim: internal error: {type(exc).__name__}: {_one_line(exc)}\n")
        return EXIT_INTERNAL
    if getattr(args, "json", False):
        sys.stdout.write(to_json(result.payload) + "\n")
    elif result.text:
        sys.stdout.write(result.text + "\n")
    if argv is None and args.command == "run":
        _exit_now(result.exit_code)
    return result.exit_code


def _exit_now(code: int) -> None:
    """End the ``cosim run`` process without the interpreter's teardown.

    Everything is written and closed by then (time series, summary, figures); the teardown would
    only finalise the modules (numba's compiler, matplotlib, scipy, JSBSim), 0.6-0.8 s of a 4-5 s
    warm run on the project's machine.
    """
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def _one_line(exc: BaseException) -> str:
    """The message of `exc` on one line."""
    return " ".join(str(exc).split()) or type(exc).__name__


def _dispatch(args: argparse.Namespace) -> JobResult:
    if args.command == "animate":
        return animate_job(args.run_dir, output=args.output, fmt=args.fmt, fps=args.fps, every=args.every)
    if args.command == "sweep":
        return sweep_job(
            args.sweep_file, output=args.output, workers=args.workers, scheduler=args.scheduler,
            overrides=args.overrides, retry_failed=args.retry_failed, progress=not args.quiet,
            force_workers=args.force_workers,
        )  # fmt: skip
    scenario = load_scenario(args.scenario, args.overrides)
    if args.command == "equilibrium":
        return equilibrium_job(
            scenario, model=args.model, drogue_radius_m=args.drogue_radius, output=args.output, plot=args.plot
        )
    if args.command == "plan":
        return plan_job(scenario, output=args.output, strict=args.strict)
    if args.command == "run":
        if args.fresh_design:
            os.environ[FRESH_DESIGN_ENV] = "1"  # read by the design cache, here and in any worker
        return run_job(
            scenario, output=args.output, strict=args.strict, progress=not args.quiet, plan_dir=args.plan_dir
        )
    raise InputError(f"unknown command {args.command!r}")


if __name__ == "__main__":
    raise SystemExit(main())
