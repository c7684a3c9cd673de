"""Parameter sweeps: many scenario variants run as ``equilibrium``, ``plan`` or ``run`` jobs.

``cosim sweep SWEEP.toml [-o DIR] [--workers N] [--scheduler ADDRESS] [--json]``

Sweep file
----------
A TOML file::

    name = "bank-airspeed"            # optional; names the default output directory
    description = "..."               # optional
    scenario = "paper_orbit.toml"     # base scenario: relative to this file, else scenarios/
    mode = "plan"                     # "equilibrium" | "plan" | "run"
    orbit_at_bank_limit = false       # optional, see below
    orbit_bank_fraction = 0.8         # optional, see below
    metrics = ["drogue_radius_m"]     # optional: the summary columns (default: per mode)

    [fixed]                           # optional: overrides applied to every case
    "environment.wind.model" = "none"

    [grid]                            # optional: cartesian product of these value lists
    "towplane.max_bank_deg" = [20, 25, 30]
    "towplane.airspeed_m_s" = [30, 35, 40]

    [[cases]]                         # optional: explicit cases (each a table of overrides)
    "cable.length_m" = 2000.0

    [options]                         # optional: keyword options of the job
    model = "lumped"                  # equilibrium: "lumped" | "continuum"
    strict = false                    # plan / run

    [plot]                            # optional: the heat maps
    x = "towplane.max_bank_deg"       # default: the first two grid keys
    y = "towplane.airspeed_m_s"
    metrics = ["drogue_radius_m", "drogue_altitude_excursion_m"]

Keys are the scenario's ``table.key`` names, quoted because they contain dots; values are TOML
values in the scenario's units. The cases are every combination of one ``[[cases]]`` entry
(one empty case when there are none) with one grid point, with ``[fixed]`` applied first. Each
case is a list of ``table.key=value`` override strings, exactly as ``--set`` takes them.

``orbit_at_bank_limit = true`` flies the towplane's nominal orbit at its bank limit: each case
gets ``towplane.orbit_radius_m = V^2 / (g tan(max_bank))`` from its own airspeed and bank limit
(a level coordinated turn, see :mod:`cosim.planning.limits`). It is what makes a bank-limit sweep of the
relative equilibrium (mode ``equilibrium``) meaningful. ``orbit_bank_fraction = f`` does the same
at the bank f * max_bank, leaving the autopilot (mode ``run``) a margin of bank to correct with.

``--set table.key=value`` on the command line applies to every case, before ``[fixed]`` and the
case's own keys. The base scenario (with those ``--set`` overrides) and the ``[options]`` are
checked before any case runs: a bad one is refused (exit code 2).

Execution
---------
Cases run in worker processes, one per core by default (:class:`LocalBackend`, this module's own
small pool; never more than the cases to run, and ``--workers`` beyond the cores only with
``--force-workers``), or, with ``--scheduler ADDRESS``, on an existing Dask distributed cluster
(:class:`DaskBackend`). Both have the same ``submit`` / ``results`` interface and run the same
:func:`run_case`; every path sent to a worker is absolute.

- **A worker that dies** (killed, out of memory) loses only the case it was running: the case is
  started again once, on a fresh worker, and recorded as ``error`` if its worker dies again.
  Cases that had not started are not touched.
- **Workers die with the sweep**: a local worker exits as soon as its parent is gone (Linux
  ``PR_SET_PDEATHSIG``, and a watch on the parent's pid elsewhere), so killing the sweep leaves
  no worker running. Ctrl-C stops the sweep (exit code 130) with every finished row kept.
- **One sweep per folder**: ``DIR/cosim.lock`` is locked (``flock``, :class:`cosim.app.output.
  FolderLock`, the lock every job takes) while a sweep writes into ``DIR``; a second sweep (or a
  run) into the same folder is refused (exit code 2). The lock goes with the process, however it
  ends. The folder keeps the digest of the sweep's definition (``sweep.json``,
  :func:`cosim.app.sweep_files.claim_folder`): another sweep is refused there, ``--retry-failed``
  or not. A sweep of more than :data:`cosim.app.sweep_definition.MAX_CASES` cases is refused
  before its cases are built.

Output
------
``DIR/results.csv``: one row per case: ``case_id``, one column per swept key, ``status``,
``error``, ``elapsed_s`` (wall) and ``cpu_s`` (the worker's CPU time), then the summary
metrics. A row is appended and flushed as soon as its case finishes. Status is ``ok``,
``infeasible`` (the request is not achievable: an infeasible plan, no relative equilibrium, or
no orbit within the limits, refused before flying with the limit that forbids it in ``error``),
``invalid`` (bad input, e.g. a negative cable length; ``error`` says why), ``stopped`` (a ``run``
that stopped early: slack cable, stall, autopilot saturation; the stop reason in ``error``) or
``error`` (an internal failure). A failing case never stops the others.

The case id is a hash of the mode, the job options and the case's overrides, so a rerun into
the same directory recognises finished cases and skips them; only ``error`` cases are run
again, and with ``--retry-failed`` also the ``invalid`` ones. ``results.csv`` never holds two
rows of one case: rows to be computed again are removed before the sweep starts, and at the end
the file is rewritten in the order of the cases. Each case also has ``DIR/cases/<id>/``: the
job's own files, ``case.json`` (the row and the full payload) and ``attempts.log`` (one line per
time the case was started, with the worker's pid).

Exit code: 0 when every case has an answer (``ok``, ``infeasible``, or some ``invalid``); 1 when
any case is ``error`` or ``stopped`` (it failed for a reason other than infeasibility), or when no
case has an answer; 130 when interrupted.

Plots: ``DIR/sweep_<metric>.png`` (the metric's name made safe for a file name) heat maps of
each plot metric over the two plot axes, with infeasible cases boxed (orange) and failed ones
crossed out (red).
"""

from __future__ import annotations

import math
import os
import signal
import threading
import time
from collections import deque
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cosim.app.equilibrium_job import equilibrium_job
from cosim.app.metrics_table import metric_value
from cosim.app.output import JobResult, prepare_output, safe_name, write_json
from cosim.app.plan_job import plan_job
from cosim.app.progress import Progress, log
from cosim.app.run_job import run_job
from cosim.app.scenario import load_scenario
from cosim.app.sweep_definition import (  # noqa: F401
    DEFAULT_METRICS,
    MODES,
    CaseSpec,
    Sweep,
    case_identifier,
    load_sweep,
    toml_value,
)
from cosim.app.sweep_files import STATUSES, CaseStatus, FolderLock, ResultsTable, claim_folder
from cosim.app.sweep_plots import plot_sweep
from cosim.coupling.status import RunStatus
from cosim.errors import EXIT_INTERRUPTED, InfeasibleError, InputError
from cosim.physics.atmosphere import GRAVITY_M_S2
from cosim.physics.processors import cores, share_processors
from cosim.physics.storage import check_cache_directory

#: Statuses of a case that failed (``--retry-failed`` computes them again).
FAILED = (CaseStatus.INVALID, CaseStatus.STOPPED, CaseStatus.ERROR)
#: How many times a case is started again after its worker died.
WORKER_DEATH_RETRIES = 1
#: Workers that may die before taking a case (then the sweep gives up: an internal failure).
MAX_LOST_WORKERS = 10


# --------------------------------------------------------------------------- one case (in a worker)
def run_case(spec: CaseSpec) -> dict[str, Any]:
    """Run one case and return its result row; never raises for a failure of the case itself.

    Writes the job's files, ``case.json`` and a line of ``attempts.log`` in ``spec.output``.
    """
    out = Path(spec.output)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "attempts.log", "a") as handle:
        handle.write(f"{time.time():.6f} pid={os.getpid()}\n")
    start, cpu_start = time.perf_counter(), time.process_time()
    row: dict[str, Any] = {"case_id": spec.case_id, **spec.params}
    payload: dict[str, Any] = {}
    try:
        overrides = list(spec.overrides)
        scenario = load_scenario(spec.scenario, overrides)
        if spec.orbit_bank_fraction is not None:
            tp = scenario.towplane
            bank = spec.orbit_bank_fraction * tp.max_bank_rad
            radius = tp.airspeed_m_s**2 / (GRAVITY_M_S2 * math.tan(bank))
            scenario = load_scenario(spec.scenario, overrides + [f"towplane.orbit_radius_m={radius!r}"])
        result = _run_job(scenario, spec.mode, spec.options, out)
        payload = result.payload
        metrics = case_metrics(spec.mode, payload, spec.metrics)
        infeasible = metrics.get("feasible") is False or (
            spec.mode == "equilibrium" and not payload.get("solutions")
        )
        status = CaseStatus.INFEASIBLE if infeasible or result.exit_code == 2 else CaseStatus.OK
        error = violated_limits(payload) if status == CaseStatus.INFEASIBLE else ""
        stopped = spec.mode == "run" and payload.get("status") not in (None, RunStatus.COMPLETED)
        if stopped:  # the co-simulation ran and stopped early: a failure of the flight, not an answer
            status = CaseStatus.STOPPED
            error = f"stopped: {payload.get('status')}: {payload.get('message', '')}"
        elif result.exit_code not in (0, 2):
            status = CaseStatus.ERROR
        row.update(status=status, error=error, **metrics)
    except InfeasibleError as exc:  # refused before flying: no orbit or plan within the limits
        row.update(status=CaseStatus.INFEASIBLE, error=str(exc))
    except InputError as exc:
        row.update(status=CaseStatus.INVALID, error=str(exc))
    except Exception as exc:  # a case's internal failure is data, not the sweep's end
        row.update(status=CaseStatus.ERROR, error=f"{type(exc).__name__}: {exc}")
    row["elapsed_s"] = time.perf_counter() - start
    row["cpu_s"] = time.process_time() - cpu_start

    write_json(out / "case.json", {"row": row, "overrides": list(spec.overrides), "payload": payload})
    return row


def violated_limits(payload: Mapping[str, Any]) -> str:
    """Why a job's answer is infeasible: ``"violated: <limits>"`` from its payload ("" if it names none).

    A flatness plan lists them (``violated_limits``); a wind orbit's plan and a run's limit report
    mark each check (``limits.<name>.ok``).
    """
    names = payload.get("violated_limits")
    checks = payload.get("limits")
    if not names and isinstance(checks, Mapping):
        names = [k for k, c in checks.items() if isinstance(c, Mapping) and c.get("ok") is False]
    if not isinstance(names, list | tuple) or not names:
        return ""
    return "violated: " + ", ".join(str(n) for n in names)


def _run_job(scenario, mode: str, options: Mapping[str, Any], output: Path) -> JobResult:
    if mode == "equilibrium":
        return equilibrium_job(scenario, output=output, **options)
    if mode == "plan":
        return plan_job(scenario, output=output, **options)
    return run_job(scenario, output=output, progress=False, **options)


def case_metrics(mode: str, payload: Mapping[str, Any], names: Iterable[str]) -> dict[str, Any]:
    """The summary columns of a job payload.

    For ``equilibrium`` the row describes one solution (the stable one of smallest drogue
    radius, else the smallest), with ``solutions`` the number found and ``bank_deg`` the
    towplane's coordinated-turn bank atan(V^2/(g R)). A ``plan.json`` payload's ``status``
    (``"feasible"``/``"infeasible"``) gives ``feasible``. Other names are looked up with
    their row of :data:`cosim.app.metrics_table.METRICS`.
    """
    source: Mapping[str, Any] = payload
    if mode == "equilibrium":
        solutions = list(payload.get("solutions", []))
        chosen = sorted(solutions, key=lambda s: (s.get("stable") is False, s["drogue_radius_m"]))
        source = dict(chosen[0]) if chosen else {}
        source["solutions"] = len(solutions)
        if chosen:
            v, r = source["towplane_airspeed_m_s"], source["towplane_radius_m"]
            source["bank_deg"] = math.degrees(math.atan(v**2 / (GRAVITY_M_S2 * r)))
    elif "feasible" not in payload and payload.get("status") in ("feasible", "infeasible"):
        source = {**payload, "feasible": payload["status"] == "feasible"}  # the plan.json form
    return {name: metric_value(source, name, mode) for name in names}


# --------------------------------------------------------------------------- backends
@dataclass
class Outcome:
    """What a backend reports for a case: its row, or why its worker gave none."""

    spec: CaseSpec
    row: dict[str, Any] | None
    failure: str = ""  # the worker died (or the cluster lost it): the case may be retried


def _die_with_parent(parent_pid: int) -> None:
    """Make this worker process end when its parent does (module docstring)."""
    try:  # Linux: the kernel sends SIGKILL when the parent dies
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass

    def watch() -> None:  # everywhere: poll the parent's pid
        while True:
            if os.getppid() != parent_pid:
                os._exit(1)
            time.sleep(0.5)

    if os.getppid() != parent_pid:  # the parent died before we could ask
        os._exit(1)
    threading.Thread(target=watch, daemon=True).start()


def _worker_main(connection, parent_pid: int, threads: int | None = None) -> None:
    """A local worker: run the cases it is sent until it is sent None (`threads`: of its batches)."""
    _die_with_parent(parent_pid)
    if threads is not None:
        share_processors(threads)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    while True:
        try:
            spec = connection.recv()
        except (EOFError, OSError):
            return
        if spec is None:
            return
        connection.send(run_case(spec))


class _Worker:
    """One local worker process and its pipe."""

    def __init__(self, context, threads: int | None = None) -> None:
        parent, child = context.Pipe()
        self.connection = parent
        self.process = context.Process(target=_worker_main, args=(child, os.getpid(), threads), daemon=True)
        self.process.start()
        child.close()
        self.spec: CaseSpec | None = None

    def stop(self, timeout_s: float = 5.0) -> None:
        if self.process.is_alive():
            try:
                self.connection.send(None)
            except OSError:
                pass
            self.process.join(timeout_s if self.spec is None else 0.0)
        if self.process.is_alive():
            self.process.kill()
            self.process.join(timeout_s)
        self.connection.close()


class LocalBackend:
    """Worker processes on this machine (one per core by default), one case at a time each.

    A worker that dies loses only the case it holds (reported as an :class:`Outcome` with a
    `failure`) and is replaced; queued cases wait for the next free worker.
    """

    def __init__(self, workers: int | None = None) -> None:
        import multiprocessing

        self.workers = workers or cores()
        self._context = multiprocessing.get_context("spawn")
        # several workers share the processors: one thread each for their batches of compiled runs
        self._threads = 1 if self.workers > 1 else None
        self._pool = [self._new_worker() for _ in range(self.workers)]
        self._queue: deque[CaseSpec] = deque()
        self._lost = 0

    def _new_worker(self) -> _Worker:
        return _Worker(self._context, self._threads)

    def submit(self, spec: CaseSpec) -> None:
        """Queue a case."""
        self._queue.append(spec)
        self._dispatch()

    def _dispatch(self) -> None:
        for k, worker in enumerate(self._pool):
            if worker.spec is not None or not self._queue:
                continue
            if not worker.process.is_alive():  # an idle worker died (killed between cases): replace it
                worker.stop()
                worker = self._pool[k] = self._new_worker()
            spec = self._queue.popleft()
            try:
                worker.connection.send(spec)
                worker.spec = spec
            except OSError:  # it died just now: the case waits for the next worker
                self._queue.appendleft(spec)
                worker.stop()
                self._pool[k] = self._new_worker()
                self._lost += 1
                if self._lost > MAX_LOST_WORKERS:
                    raise RuntimeError("the sweep's worker processes die before they take a case") from None

    def results(self) -> Iterator[Outcome]:
        """Yield an :class:`Outcome` as each case ends, until none is queued or running."""
        from multiprocessing.connection import wait

        while True:
            self._dispatch()
            busy = [w for w in self._pool if w.spec is not None]
            if not busy:
                if self._queue:
                    continue
                return
            waiting = [w.connection for w in busy] + [w.process.sentinel for w in busy]
            ready = set(wait(waiting, timeout=1.0))
            for worker in busy:
                spec = worker.spec
                if worker.connection in ready or worker.connection.poll():
                    try:
                        row = worker.connection.recv()
                    except (EOFError, OSError):
                        row = None
                    if row is not None:
                        worker.spec = None
                        self._dispatch()
                        yield Outcome(spec, row)
                        continue
                if worker.process.sentinel in ready or not worker.process.is_alive():
                    worker.process.join(1.0)
                    code = worker.process.exitcode
                    worker.spec = None
                    worker.connection.close()
                    self._pool[self._pool.index(worker)] = self._new_worker()
                    self._dispatch()
                    yield Outcome(spec, None, f"worker process {worker.process.pid} died (exit code {code})")

    def close(self) -> None:
        """Stop every worker (those still running a case are killed)."""
        self._queue.clear()
        for worker in self._pool:
            worker.stop()

    def describe(self) -> str:
        """One line for the log."""
        return f"{self.workers} local worker process(es)"


class DaskBackend:
    """An existing Dask distributed cluster, reached through its scheduler address."""

    def __init__(self, address: str) -> None:
        from distributed import Client, as_completed

        try:
            self._client = Client(address, timeout="10s")
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            raise InputError(f"--scheduler {address}: cannot connect: {exc}") from None
        self.address = address
        self._futures: dict[Any, CaseSpec] = {}
        self._done = as_completed()

    def submit(self, spec: CaseSpec) -> None:
        """Start a case on the cluster."""
        key = f"cosim-case-{spec.case_id}-{time.time_ns()}"
        future = self._client.submit(run_case, spec, pure=False, key=key)
        self._futures[future] = spec
        self._done.add(future)

    def results(self) -> Iterator[Outcome]:
        """Yield an :class:`Outcome` as each case ends."""
        while self._futures:
            future = next(self._done)
            spec = self._futures.pop(future)
            try:
                yield Outcome(spec, future.result())
            except Exception as exc:  # the cluster lost the worker (KilledWorker) or the task failed
                yield Outcome(spec, None, f"{type(exc).__name__}: {exc}")

    def close(self) -> None:
        """Cancel what is left and disconnect from the cluster (the cluster keeps running)."""
        for future in list(self._futures):
            future.cancel()
        self._client.close()

    def describe(self) -> str:
        """One line for the log."""
        workers = len(self._client.scheduler_info().get("workers", {}))
        return f"Dask cluster at {self.address} ({workers} worker(s))"


# --------------------------------------------------------------------------- the folder and the workers
def check_workers(workers: int | None, force: bool = False) -> None:
    """Refuse fewer than one local worker, or more than :func:`cores` unless `force`."""
    if workers is None:
        return
    if workers < 1:
        raise InputError(f"--workers must be at least 1, not {workers}")
    if workers > cores() and not force:
        raise InputError(
            f"--workers {workers}: more than this machine's {cores()} cores (--force-workers to ask for it)"
        )


# --------------------------------------------------------------------------- the job
def sweep_job(
    sweep_file: str | Path,
    *,
    output: Path | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    overrides: Iterable[str] = (),
    retry_failed: bool = False,
    force_workers: bool = False,
) -> JobResult:
    """Run a sweep (see the module docstring) and return the CLI's :class:`JobResult`.

    Parameters
    ----------
    sweep_file : path
        The sweep TOML file.
    output : Path, optional
        Output directory (default ``./sweep-<name>``).
    workers : int, optional
        Local worker processes (default: one per core). Ignored with `scheduler`.
    scheduler : str, optional
        Address of a Dask distributed scheduler (``tcp://host:port``).
    progress : bool
        A progress bar with an ETA, and one stderr line per finished case.
    overrides : iterable of str
        ``table.key=value`` applied to every case, before the sweep's own keys.
    retry_failed : bool
        Compute the ``invalid`` cases again too (``error`` cases always are).
    force_workers : bool
        Allow more local `workers` than the machine has cores.

    Returns
    -------
    JobResult
        Exit code 0, 1 when a case errors or no case has an answer, 130 when interrupted.
    """
    sweep = load_sweep(sweep_file, overrides)
    check_workers(workers, force_workers)
    if sweep.mode in ("plan", "run"):
        check_cache_directory()  # the cases' autopilot designs and wind orbits are kept there
    case_folder = Path("cases") / case_identifier(sweep.mode, {}, (), None)  # every case id is as long
    out = prepare_output(
        Path(output) if output is not None else Path(f"sweep-{safe_name(sweep.name)}"), below=str(case_folder)
    )
    specs = sweep.specs(out)
    ids = [s.case_id for s in specs]
    if len(set(ids)) != len(ids):
        raise InputError(f"{sweep.source}: some cases are identical (same overrides)")
    columns = ["case_id", *sweep.parameters, "status", "error", "elapsed_s", "cpu_s", *sweep.metrics]
    lock = FolderLock(out, "sweep")
    try:
        claim_folder(out, sweep)
    except InputError:
        lock.release()
        raise
    table = None
    backend = None
    interrupted = False
    counts = dict.fromkeys(STATUSES, 0)
    done: set[str] = set()
    start = time.perf_counter()
    try:
        table = ResultsTable(out / "results.csv", columns, FAILED if retry_failed else (CaseStatus.ERROR,))
        done = table.finished() & set(ids)
        todo = [s for s in specs if s.case_id not in done]
        if todo:
            local = min(workers or cores(), len(todo))  # no idle worker
            backend = DaskBackend(scheduler) if scheduler else LocalBackend(local)
            log(
                f"sweep {sweep.name}: {len(specs)} case(s), {len(done)} already finished, "
                f"{len(todo)} to run on {backend.describe()}"
            )
            _run_cases(backend, todo, table, counts, progress, f"sweep {sweep.name}")
        else:
            log(f"sweep {sweep.name}: all {len(specs)} case(s) already finished")
    except KeyboardInterrupt:
        interrupted = True
        log(f"sweep {sweep.name}: interrupted; the finished rows are kept")
    finally:
        if backend is not None:
            backend.close()
        if table is not None:
            table.close()
            table.rewrite(ids)
        lock.release()
    wall = time.perf_counter() - start
    rows = [table.rows[i] for i in ids if i in table.rows]
    plots = [] if interrupted else plot_sweep(
        rows, out, name=sweep.name, parameters=sweep.parameters, grid_keys=sweep.grid_keys, plot=sweep.plot,
        metrics=sweep.metrics,
    )  # fmt: skip
    totals = dict.fromkeys(STATUSES, 0)
    for row in rows:
        totals[row["status"]] += 1
    answered = totals[CaseStatus.OK] + totals[CaseStatus.INFEASIBLE]
    broken = totals[CaseStatus.ERROR] + totals[CaseStatus.STOPPED]  # failed, not for infeasibility
    failed = broken > 0 or (len(rows) == len(specs) and answered == 0)
    payload = {
        "sweep": sweep.name,
        "mode": sweep.mode,
        "scenario": str(sweep.scenario),
        "output": str(out),
        "results_csv": str(out / "results.csv"),
        "cases": len(specs),
        "computed": sum(counts.values()),
        "skipped": len(done),
        "status": totals,
        "computed_status": counts,
        "interrupted": interrupted,
        "wall_time_s": wall,
        "plots": [str(p) for p in plots],
        "rows": rows,
    }
    text = (
        f"sweep {sweep.name} ({sweep.mode}): {len(specs)} case(s), computed {sum(counts.values())} in "
        f"{wall:.1f} s; " + ", ".join(f"{k} {v}" for k, v in totals.items())
        + (" (interrupted)" if interrupted else "")
        + ("; every case failed" if answered == 0 and rows else "")
        + f"\nresults: {out / 'results.csv'}"
    )
    exit_code = EXIT_INTERRUPTED if interrupted else (1 if failed else 0)
    return JobResult(payload, text, exit_code)


def _run_cases(
    backend, todo: list[CaseSpec], table: ResultsTable, counts: dict, progress: bool, label: str
) -> None:
    """Run the cases on the backend, appending each row as it comes (counted by status in `counts`).

    A case whose worker died is started once more (:data:`WORKER_DEATH_RETRIES`).
    """
    deaths: dict[str, int] = {}
    bar = Progress(label, enabled=progress, total=len(todo), unit="cases")
    for spec in todo:
        backend.submit(spec)
    finished = 0
    try:
        for outcome in backend.results():
            spec = outcome.spec
            if outcome.row is None:
                deaths[spec.case_id] = deaths.get(spec.case_id, 0) + 1
                if deaths[spec.case_id] <= WORKER_DEATH_RETRIES:
                    if progress:
                        bar.write(f"{spec.case_id}: {outcome.failure}; starting it again")
                    backend.submit(spec)
                    continue
                row = {"case_id": spec.case_id, **spec.params, "status": CaseStatus.ERROR,
                       "error": f"{outcome.failure} (twice)"}  # fmt: skip
            else:
                row = outcome.row
            table.append(row)
            counts[row["status"]] += 1
            finished += 1
            if progress:
                params = ", ".join(f"{k}={v}" for k, v in spec.params.items())
                note = f": {row['error']}" if row.get("error") else ""
                bar.write(f"[{finished}/{len(todo)}] {spec.case_id} {row['status']} ({params}){note}")
                bar(finished / len(todo))
    finally:
        bar.close()
