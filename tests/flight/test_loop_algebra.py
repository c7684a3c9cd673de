"""The design's loop algebra against python-control (issue 19: the design's cost, not its answer).

:func:`cosim.flight.loop_algebra.connect_by_name` closes the loops by matrix algebra where
``control.interconnect`` builds and linearizes a nonlinear interconnection (0.2 s a call); the
yaw damper's root-locus scan takes every gain's closed loop from two of them. Both are checked
here against python-control's own interconnection of the same blocks, on the baseline's linear
model with the baseline design's gains.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
from towplane_helpers import trimmed_at

from cosim.flight import loop_algebra
from cosim.flight.design_plant import design_plant, signal_rows
from cosim.flight.design_point import BASELINE
from cosim.flight.loop_shaping import DesignTargets, design_gains

pytestmark = pytest.mark.jsbsim


@pytest.fixture(scope="module")
def loops(new_towplane):
    lin = trimmed_at(BASELINE, new_towplane).linearize()
    plant = design_plant(lin, None)
    model = loop_algebra.ClosedLoopModel(plant, signal_rows(plant), 1.0 / 120.0, DesignTargets().delay_frames)
    return model, design_gains(lin)


@pytest.mark.parametrize("mode", ["orbit", "path"])
def test_each_loop_broken_and_closed_equals_python_controls_interconnection(loops, mode):
    model, tuning = loops
    for loop in [None, *loop_algebra.LOOPS]:
        rename = {loop_algebra.LOOPS[loop]: "open_in"} if loop else {}
        blocks = loop_algebra.plant_blocks(model, rename) + loop_algebra.controller_blocks(
            model, tuning, mode, rename
        )
        inputs = ["open_in"] if loop else []
        outputs = [loop_algebra.LOOPS[loop], "y[3]"] if loop else []
        reference = control.interconnect(blocks, inplist=inputs, outlist=outputs, check_unused=False)
        ours = loop_algebra.connect_by_name(blocks, inputs, outputs)
        for name in "ABCD":
            want, got = np.asarray(getattr(reference, name)), np.asarray(getattr(ours, name))
            assert got.shape == want.shape, (loop, name)
            if want.size:
                # python-control linearizes its interconnection numerically: agreement to round-off
                scale = max(np.abs(want).max(), 1.0)
                np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * scale, err_msg=f"{loop} {name}")


def test_the_yaw_dampers_scan_is_exact_because_the_closed_loop_is_affine_in_its_gain(loops):
    """A(k) = A(0) + k (A(1) - A(0)) of the scan against python-control at other gains."""
    from dataclasses import replace

    model, tuning = loops
    at_zero = loop_algebra.yaw_closed_loop_matrix(model, tuning, 0.0)
    per_gain = loop_algebra.yaw_closed_loop_matrix(model, tuning, 1.0) - at_zero
    assert np.abs(per_gain).max() > 1e-3  # the gain does move the loop
    rename = {"rud": "open_in"}
    for k in (0.37, 2.2):
        g_k = replace(tuning, gains=replace(tuning.gains, yaw_rate_s=k))
        blocks = loop_algebra.plant_blocks(model, rename) + loop_algebra.controller_blocks(
            model, g_k, "orbit", rename
        )
        broken = control.interconnect(blocks, inplist=["open_in"], outlist=["rud"], check_unused=False)
        direct = np.asarray(control.feedback(-broken, 1).A)
        np.testing.assert_allclose(at_zero + k * per_gain, direct, rtol=0, atol=1e-9 * np.abs(direct).max())
