"""What every test shares: a private cache folder, the long-run switch, the JSBSim towplane.

* **Caches.** The autopilot design cache (``cosim.flight.design_cache``) and the wind-orbit cache
  (``cosim.app.wind_plan``) live in ``$COSIM_CACHE_DIR``, by default ``~/.cache/cosim``. The suite
  points that variable at a temporary folder made for the session before any test runs (under
  pytest-xdist: by the controller, so that the workers and every subprocess they start share
  it), and removes the folder at the end. The user's cache is neither read nor written, and a
  test never finds a cache that it did not fill itself or that another test happened to fill: a
  test that needs a warm cache warms it (``tests/planning/test_wind_orbit.py``,
  ``tests/flight/test_design_cache.py``).
* **Long runs.** ``COSIM_LONG=1`` selects the full form of the long physics runs. It is read
  here only: tests ask the session fixture ``long_run``, and a case that exists only in the long
  form carries the marker ``long`` (skipped unless ``COSIM_LONG=1``).
* **Threads.** Under pytest-xdist, ``COSIM_THREADS`` and the BLAS libraries' thread counts are 1
  unless set: the workers share the cores.
* **Order.** The files that cost the most run first (``HEAVY_FILES``), so that no worker is left
  with one of them at the end while the other idles. pytest-xdist hands the files out in the
  collection's order only with ``--no-loadscope-reorder`` (``pyproject.toml``): by default
  (xdist 3.9) it sorts them by their number of tests, and this list was ignored (a fresh clone's
  suite: 6:03 min with the sort, 5:07 min without, on the same machine).
* **The towplane.** ``new_towplane(**kwargs)`` builds a fresh JSBSim towplane
  (``cosim.flight.towplane.Towplane``), for tests and their module fixtures.

Markers (``pyproject.toml``): ``slow`` for long physics validation runs (CI runs every form under
a minute), ``jsbsim`` for tests of the JSBSim flight model, ``long`` for the long forms.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

#: The environment variable that switches on the long forms of the physics runs.
LONG_ENV = "COSIM_LONG"
#: The environment variable naming cosim's cache folder (read by the package).
CACHE_ENV = "COSIM_CACHE_DIR"
#: The environment variable of the compiled batches' thread count (cosim.physics.processors).
THREADS_ENV = "COSIM_THREADS"
#: The linear-algebra libraries' thread counts, read when they are loaded.
BLAS_THREADS_ENV = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")

#: The costliest test files, heaviest first: the seconds of their tests among the slowest 120 of
#: `python -m pytest --durations=120` on a fresh clone (2-core AMD EPYC, a467f7c, 2026-12-24):
#: 136, 101, 87, 83, 68, 63, 61, 60, 60, 55, 52, 52, 49.
#: Only the order of the run depends on this list; a file missing from it runs after them.
HEAVY_FILES = (
    "integration/test_flown_wind_orbits.py",
    "integration/test_flown_transitions.py",
    "planning/test_periodic_fit.py",
    "coupling/test_frame_kernel.py",
    "planning/test_flatness.py",
    "flight/test_design_continuity.py",
    "planning/test_wind_orbit.py",
    "physics/test_equilibrium.py",
    "app/test_bad_input.py",
    "coupling/test_drogue_feedback.py",
    "app/test_faults.py",
    "integration/test_tightest_orbit_flights.py",
    "app/test_plan_folder_and_animate.py",
)

_LONG = os.environ.get(LONG_ENV) == "1"
_CACHE_KEY = pytest.StashKey[str]()
_TESTS = Path(__file__).resolve().parent


def pytest_configure(config: pytest.Config) -> None:
    """Point cosim's caches at a folder of this session's own, before any test runs."""
    if hasattr(config, "workerinput"):  # an xdist worker: the controller's folder, inherited
        if os.environ.get(CACHE_ENV):
            return
    folder = tempfile.mkdtemp(prefix="cosim-test-cache-")
    os.environ[CACHE_ENV] = folder
    config.stash[_CACHE_KEY] = folder
    if getattr(config.option, "numprocesses", None):
        # The xdist workers already use every core: one thread each for the compiled batches and
        # the linear algebra (cosim.physics.processors.share_processors, here by the environment
        # the workers and their subprocesses inherit), not as many threads as cores in every worker.
        for name in (THREADS_ENV, *BLAS_THREADS_ENV):
            os.environ.setdefault(name, "1")


def pytest_unconfigure(config: pytest.Config) -> None:
    folder = config.stash.get(_CACHE_KEY, None)
    if folder:
        shutil.rmtree(folder, ignore_errors=True)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Skip the cases marked ``long`` unless ``COSIM_LONG=1``; mark ``jsbsim`` what flies a towplane;
    the files of ``HEAVY_FILES`` first (in every worker alike: the order is the files' paths only)."""
    skip = pytest.mark.skip(reason=f"long form: {LONG_ENV}=1 runs it")
    for item in items:
        if not _LONG and item.get_closest_marker("long"):
            item.add_marker(skip)
        if "new_towplane" in getattr(item, "fixturenames", ()) and not item.get_closest_marker("jsbsim"):
            item.add_marker(pytest.mark.jsbsim)
    rank = {name: index for index, name in enumerate(HEAVY_FILES)}

    def heaviness(item: pytest.Item) -> int:
        path = item.path.resolve()
        relative = path.relative_to(_TESTS).as_posix() if path.is_relative_to(_TESTS) else str(path)
        return rank.get(relative, len(rank))

    items.sort(key=heaviness)  # stable: each file's tests keep their order


@pytest.fixture(scope="session")
def long_run() -> bool:
    """True when the full (long) form of the physics runs is requested (``COSIM_LONG=1``)."""
    return _LONG


@pytest.fixture(scope="session")
def new_towplane() -> Callable[..., Any]:
    """A maker of fresh JSBSim towplanes: ``new_towplane()``, ``new_towplane(dt_s=1 / 120)``.

    Each call builds its own JSBSim instance (a towplane's state is its test's own); the
    arguments are those of :class:`cosim.flight.towplane.Towplane`.
    """
    from cosim.flight.towplane import Towplane

    def make(*args: Any, **kwargs: Any) -> Towplane:
        return Towplane(*args, **kwargs)

    return make
