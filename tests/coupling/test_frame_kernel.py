"""The coupled frame in one compiled call (cosim.coupling.frame_kernel) against the Python objects' path.

The reference path (``CoSimulation(frames="reference")``: the host, the towplane wrapper, the
cable model and the autopilot as Python objects, each frame through their methods) is what the
compiled path must reproduce: the same scenario flown both ways gives the same log, cable state,
autopilot state and towplane read-out, to round-off (the kernel calls the same compiled functions
in the same order: in practice bit for bit). Three scenarios cover the three ways a frame differs:
the default orbit (orbit mode, the force extrapolated), a planned transition (path mode: the
reference written from Python before the law runs ahead), a wind orbit (JSBSim's wind set every
frame, the force not extrapolated) and the wind orbit in turbulence (the gusts sampled before every
frame, the nodes' every 24th). Then cost assertions: the compiled path calls none of the
per-frame Python methods, one kernel call per frame; and the kernel's numba cache is dropped when a
source it compiles in changes.
"""

from __future__ import annotations

import functools
from dataclasses import astuple
from pathlib import Path

import numpy as np
import pytest

from cosim.app.run_job import build_simulation, choose_plan
from cosim.app.scenario import load_scenario
from cosim.coupling import frame_kernel
from cosim.coupling.hosts import JSBSimHost
from cosim.flight.towplane import Towplane
from cosim.physics.cable import CableModel

pytestmark = pytest.mark.jsbsim

#: Round-off: the compiled and the reference path run the same arithmetic; 1e-12 relative leaves
#: room for a compiler that orders a sum differently, far below any physical effect.
RTOL = 1e-12


@functools.cache
def _planned(name: str | tuple[str, ...] | None):
    """The scenario and its plan (data, not changed by a flight): one planning for both paths."""
    name, *overrides = name if isinstance(name, tuple) else (name,)
    scenario = load_scenario(name, overrides)
    return scenario, choose_plan(scenario)


def _simulation(name: str | tuple[str, ...] | None, frames: str):
    scenario, plan = _planned(name)
    co, _ = build_simulation(scenario, plan, host="jsbsim")
    co.frames = frames
    co.output_every = 2  # the law runs ahead in every other frame, the checks in the others
    return co


def _flown(name: str | None, frames: str, duration_s: float) -> dict[str, object]:
    co = _simulation(name, frames)
    first = co.run(duration_s)
    second = co.run(0.25)  # a run continued from where the last one stopped
    host = co.host
    return {
        "status": (first.status, second.status, first.steps, second.steps),
        "logs": (first.log.table(), second.log.table()),
        "cable": co.cable.host_step_buffer.copy(),
        "autopilot": host.autopilot._buffer.copy(),
        "towplane": host.towplane.frame_buffer.copy(),
        "times": (host.time_s, co.cable.time_s),
        "controls": host.towplane.controls,
        "compiled": co._compiled is not None,
    }


TURBULENT = ("wind_plain_orbit", "environment.turbulence.model=von_karman", "environment.turbulence.seed=2")


@pytest.mark.parametrize(
    "name",
    [None, "fig8_band_limited_transition", "wind_plain_orbit", TURBULENT],
    ids=["orbit", "path", "wind", "turbulence"],
)
def test_compiled_frames_fly_as_the_python_objects(name):
    reference = _flown(name, "reference", 1.5)
    compiled = _flown(name, "compiled", 1.5)
    assert compiled["compiled"] and not reference["compiled"]
    assert compiled["status"] == reference["status"]
    for ours, theirs in zip(compiled["logs"], reference["logs"], strict=True):
        assert ours.keys() == theirs.keys()
        for column in theirs:
            np.testing.assert_allclose(ours[column], theirs[column], rtol=RTOL, atol=0.0, err_msg=column)
    for part in ("cable", "autopilot", "towplane"):
        np.testing.assert_allclose(compiled[part], reference[part], rtol=RTOL, atol=0.0, err_msg=part)
    assert compiled["times"] == reference["times"]
    controls = astuple(compiled["controls"]), astuple(reference["controls"])
    np.testing.assert_allclose(*controls, rtol=RTOL, atol=0.0)


def test_a_compiled_frame_calls_no_per_frame_python_method(monkeypatch):
    co = _simulation(None, "compiled")
    co.output_every = 12
    counts = {"kernel": 0}
    kernel = frame_kernel._entry_point()

    def counted_kernel(*args):
        counts["kernel"] += 1
        return kernel(*args)

    monkeypatch.setattr(frame_kernel, "_entry_point", lambda: counted_kernel)
    for cls, method in (
        (JSBSimHost, "advance"),
        (CableModel, "advance"),
        (Towplane, "_read_frame"),
        (Towplane, "set_tow_force"),
    ):
        key = f"{cls.__name__}.{method}"
        counts[key] = 0
        original = getattr(cls, method)

        def counted(*args, _original=original, _key=key, **kwargs):
            counts[_key] += 1
            return _original(*args, **kwargs)

        monkeypatch.setattr(cls, method, counted)
    law = co.host._update  # the autopilot's update_values, as the host calls it

    def counted_law(time_s):
        counts["Autopilot.update_values"] += 1
        return law(time_s)

    counts["Autopilot.update_values"] = 0
    monkeypatch.setattr(co.host, "_update", counted_law)
    frames = 240
    result = co.run(frames * co.dt_s)
    assert result.steps == frames
    samples = frames // co.output_every
    assert counts["kernel"] == frames  # one compiled call per frame
    # the law outside the kernel only at the start and after the output samples (the checks read
    # the autopilot there), the cable and the towplane's read-out never
    assert counts["Autopilot.update_values"] == samples  # the start, and after each sample but the last
    assert counts["JSBSimHost.advance"] == counts["CableModel.advance"] == 0
    # the towplane read afresh only before the first frame (the start's sample and law), not per frame
    assert counts["Towplane._read_frame"] <= 3 and counts["Towplane.set_tow_force"] == 0


def test_the_kernel_cache_is_dropped_when_a_source_changes(monkeypatch, tmp_path):
    flushed = []

    class FakeCache:
        _cache_path = str(tmp_path)

        def flush(self):
            flushed.append(True)

    monkeypatch.setattr(frame_kernel.coupled_frame, "_cache", FakeCache(), raising=False)
    digest = ["sources one"]
    monkeypatch.setattr(frame_kernel, "_sources_digest", lambda: digest[0])
    frame_kernel._drop_stale_cache()  # no stamp yet: dropped, stamped
    frame_kernel._drop_stale_cache()  # unchanged: kept
    assert len(flushed) == 1
    digest[0] = "sources two"
    frame_kernel._drop_stale_cache()
    assert len(flushed) == 2
    assert (tmp_path / "frame_kernel.sources.sha256").read_text() == "sources two"


def test_the_sources_digest_covers_the_law_and_the_cable_kernels(monkeypatch):
    """An edit of any module the kernel compiles in changes the digest (here: the files it reads)."""
    read = []
    original = Path.read_bytes

    def recording(self):
        read.append(self.name)
        return original(self)

    monkeypatch.setattr(Path, "read_bytes", recording)
    frame_kernel._sources_digest()
    for module in ("autopilot_law.py", "kernels.py", "hitch.py", "frames.py", "forces.py", "frame_kernel.py"):
        assert module in read


def test_objects_with_a_replaced_per_frame_method_are_stepped_through_their_methods():
    """A recorder put on the host (as tests do) sees every frame: the compiled path steps aside."""
    co = _simulation(None, "compiled")
    frames = []
    advance = co.host.advance

    def recording():
        frames.append(co.host.time_s)
        advance()

    co.host.advance = recording
    result = co.run(24 * co.dt_s)
    assert len(frames) == result.steps == 24
    assert co._compiled is None
