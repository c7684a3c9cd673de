"""The cable kernels' gust inputs: the same air as a wind, compiled and reference agree, off is off."""

from __future__ import annotations

import numpy as np
import pytest

from cosim.physics.atmosphere import WindField
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters, straight_hanging_state

CABLE = CableParameters(length_m=300.0, links=6)
DROGUE = DrogueParameters()
TOP = np.array([0.0, 0.0, 1000.0])
TOP_V = np.array([30.0, 5.0, 0.0])


def _state(model: CableModel):
    q, v = straight_hanging_state(TOP, CABLE)
    q[:, 0] -= np.linspace(5.0, 60.0, CABLE.links)  # trailing aft, so drag and tangents mix
    v[:] = TOP_V * 0.9
    return q, v


def _fly(model: CableModel, steps: int = 40, gust=None) -> np.ndarray:
    q, v = _state(model)
    model.init(TOP, TOP_V, q, v, tow_acceleration=np.zeros(3))
    if gust is not None:
        model.set_gust(*gust)
    p = TOP.copy()
    for k in range(steps):
        p = p + TOP_V / 120.0
        model.step(k / 120.0, 1.0 / 120.0, p, TOP_V, np.zeros(3))
    return np.concatenate([model.positions_m.ravel(), model.tow_force_N])


def test_uniform_gust_is_a_uniform_wind() -> None:
    """A horizontal gust equal at every point is the same air as a uniform wind of that speed."""
    g = np.array([3.0, -2.0, 0.0])
    windy = _fly(CableModel(CABLE, DROGUE, wind=WindField("uniform", east_m_s=3.0, north_m_s=-2.0)))
    gusty = _fly(CableModel(CABLE, DROGUE), gust=(g, np.tile(g, (CABLE.links, 1))))
    np.testing.assert_allclose(gusty, windy, rtol=0, atol=1e-9)


@pytest.mark.parametrize("lumping", ["split", "paper"])
def test_compiled_and_reference_agree_with_gusts(lumping: str) -> None:
    cable = CableParameters(length_m=300.0, links=6, lumping=lumping)
    rng = np.random.default_rng(3)
    gust = (rng.normal(size=3), rng.normal(size=(cable.links, 3)))
    out = []
    for kernel in ("compiled", "reference"):
        model = CableModel(cable, DROGUE, wind=WindField("uniform", east_m_s=4.0), kernel=kernel)
        q, v = straight_hanging_state(TOP, cable)
        model.init(TOP, TOP_V, q, v)
        model.set_gust(*gust)
        for k in range(5):
            model.step(k / 120.0, 1.0 / 120.0, TOP + TOP_V * (k + 1) / 120.0, TOP_V)
        out.append(np.concatenate([model.positions_m.ravel(), model.tow_force_N]))
    np.testing.assert_allclose(out[0], out[1], rtol=1e-9, atol=1e-9)


def test_gust_off_is_bit_identical_and_vertical_gust_acts() -> None:
    plain = _fly(CableModel(CABLE, DROGUE))
    zero = CableModel(CABLE, DROGUE)
    zero.set_gust(np.zeros(3), np.zeros((CABLE.links, 3)))
    zero.set_gust(None, None)
    assert np.array_equal(_fly(zero), plain)
    up = _fly(CableModel(CABLE, DROGUE), gust=(np.zeros(3), np.tile([0.0, 0.0, 2.0], (CABLE.links, 1))))
    assert not np.allclose(up, plain)
