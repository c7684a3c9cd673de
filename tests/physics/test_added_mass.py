"""The tow force's added mass (cosim.physics.cable.added_mass) against the hanging chain by hand.

A chain hanging straight down at rest in still air, its links rigid: accelerate its top upwards by
a and every node follows at once, so the top link carries the weight and the inertia of everything
below it, T = m_below (g + a). The force on the towplane is then -(m_cable + m_drogue)(g + a)
vertically in both lumpings (with the split lumping the towplane carries half of link 1 itself and
the top link the rest), so the vertical added mass is the whole hanging mass. Sideways, a small
acceleration of the top changes no tension at first order (the link turns, it does not stretch),
so the paper lumping has no horizontal added mass and the split lumping the half link that the
towplane carries.
"""

from __future__ import annotations

import numpy as np
import pytest

from cosim.physics.atmosphere import Atmosphere
from cosim.physics.cable import CableModel, CableParameters, DrogueParameters, straight_hanging_state
from cosim.physics.cable.added_mass import COMPILED, REFERENCE


def _hanging(lumping: str) -> CableModel:
    cable = CableParameters(length_m=200.0, links=10, linear_density_kg_m=0.05, lumping=lumping)
    model = CableModel(cable, DrogueParameters(mass_kg=3.0), Atmosphere())
    top = np.array([0.0, 0.0, 1000.0])
    q, v = straight_hanging_state(top, cable)
    model.init(top, np.zeros(3), q, v, tow_acceleration=np.zeros(3))
    return model


@pytest.mark.parametrize("lumping", ["paper", "split"])
def test_added_mass_of_a_hanging_chain_is_the_mass_below_vertically(lumping):
    model = _hanging(lumping)
    mass = np.empty(9)
    COMPILED.added_mass(model.host_step_buffer, mass)
    m_a = mass.reshape(3, 3)
    hanging = 200.0 * 0.05 + 3.0
    sideways = 0.5 * 20.0 * 0.05 if lumping == "split" else 0.0  # half of link 1 (1 kg)
    expected = np.diag([sideways, sideways, hanging])
    np.testing.assert_allclose(m_a, expected, rtol=0, atol=1e-9 * hanging)


def test_compiled_added_mass_equals_its_plain_python_reference():
    model = _hanging("split")
    q, top = model.positions_m, np.array([0.0, 0.0, 1000.0])
    c, s = np.cos(0.3), np.sin(0.3)  # the chain leant 17 deg about the north axis, and moving
    q[:] = top + (q - top) @ np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])
    model.velocities_m_s[:] = np.array([3.0, -1.0, 0.5])
    compiled, reference = np.empty(9), np.empty(9)
    COMPILED.added_mass(model.host_step_buffer, compiled)
    REFERENCE.added_mass(model.host_step_buffer, reference)
    np.testing.assert_allclose(compiled, reference, rtol=1e-9, atol=1e-9)
    assert np.abs(compiled.reshape(3, 3)[0, 2]) > 1e-3  # the lean couples east and up
