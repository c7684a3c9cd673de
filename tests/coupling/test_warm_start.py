"""A warm start compiles no numba kernel: a second process loads every kernel from numba's disk cache.

Two fresh interpreters run the per-frame work of a coupled run (the cable's host step, its
initial state, the hitch kinematics, the compiled coupled frame). The first may compile what is
not cached yet; in the second, every numba dispatcher of the package must report cache hits only
(``Dispatcher.stats``: a miss is a kernel compiled in that process). A cost assertion, not a timing.

Both use numba's cache where the suite's other processes keep it (the package's ``__pycache__``,
or ``NUMBA_CACHE_DIR`` when set), so the first interpreter usually finds every kernel compiled by
the tests before it and costs seconds, not the half-minute of a cold compile of its own. The cache
files are not compared before and after: other pytest-xdist workers may write them meanwhile.
"""

from __future__ import annotations

import json
import subprocess
import sys

_PROBE = r"""
import json, sys
import numpy as np
import numba
from cosim.physics.cable import CableModel, CableParameters, straight_hanging_state
from cosim.physics.cable import kernels
from cosim.physics.cable.parameters import DrogueParameters
from cosim.physics.atmosphere import Atmosphere, WindField
from cosim.flight import hitch

cable = CableParameters(length_m=100.0, links=5)
model = CableModel(cable, DrogueParameters(), Atmosphere(), WindField())
top = np.array([0.0, 0.0, 500.0])
q, v = straight_hanging_state(top, cable)
model.init(top, np.zeros(3), q, v, tow_acceleration=np.zeros(3))
for k in range(3):
    model.advance(model.time_s, 1 / 120, top + [0.01 * k, 0.0, 0.0], np.array([1.2, 0.0, 0.0]))
reads = np.zeros(len(hitch.FRAME_PROPERTIES))
reads[6] = 0.7
hitch.hitch_kinematics(reads, np.zeros((5, 3)), np.zeros((4, 3)))
# the coupled frame's kernel (the cable above, a towplane frame at rest, an autopilot buffer); the
# loop buffer asks for no law (every frame an output sample), which is compiled in all the same
from cosim.coupling import frame_kernel
from cosim.flight import autopilot_law
loop = np.zeros(frame_kernel.LOOP_BUFFER_SIZE)
loop[frame_kernel.L_DT] = 1 / 120
loop[frame_kernel.L_OUTPUT_EVERY] = 1
loop[frame_kernel.L_STEPS] = 10
values = tuple(0.7 if i == 6 else 0.0 for i in range(hitch.N_READS))
frame_buffer = np.zeros(hitch.FRAME_BUFFER_SIZE)
frame_kernel.coupled_frame(
    values, frame_buffer, model.host_step_buffer, np.zeros(autopilot_law.BUFFER_SIZE), loop
)
stats = {}
for module in (kernels, hitch, frame_kernel):
    for name, obj in vars(module).items():
        if isinstance(obj, numba.core.registry.CPUDispatcher) and obj.signatures:
            s = obj.stats
            stats[module.__name__ + "." + name] = [sum(s.cache_hits.values()), sum(s.cache_misses.values())]
print(json.dumps(stats))
"""


def _probe() -> dict[str, list[int]]:
    out = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_second_process_loads_every_kernel_from_the_cache():
    _probe()  # compiles what no earlier process has cached
    stats = _probe()
    assert "cosim.physics.cable.kernels.host_step" in stats
    assert "cosim.flight.hitch.hitch_kinematics" in stats
    assert "cosim.coupling.frame_kernel.coupled_frame" in stats
    compiled = {name: misses for name, (_, misses) in stats.items() if misses}
    assert not compiled, f"recompiled on a warm start: {compiled}"
    assert all(hits > 0 for hits, _ in stats.values())
