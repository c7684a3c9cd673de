"""A warm start compiles no numba kernel: a second process loads every kernel from numba's disk cache.

Two fresh interpreters run the per-frame work of a coupled run (the cable's host step, its
initial state, the hitch kinematics, the compiled coupled frame). The first may compile; in the
second, every numba dispatcher of the package must report cache hits only (``Dispatcher.stats``),
and numba's cache files must be left as they were. A cost assertion, not a timing.

Both interpreters keep numba's cache in a folder of the test's own (``NUMBA_CACHE_DIR``), not the
package's ``__pycache__``: the other tests (other pytest-xdist workers, their subprocesses) write
that one while they compile, which the comparison of the cache files would take for a recompile.
The first interpreter therefore compiles every kernel (about half a minute).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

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


def _cache_files(root: Path) -> dict[str, tuple[int, int]]:
    return {
        str(p): (p.stat().st_size, p.stat().st_mtime_ns)
        for pattern in ("*.nbi", "*.nbc")
        for p in root.rglob(pattern)
    }


def _probe(cache: Path) -> dict[str, list[int]]:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    out = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True, check=True, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_second_process_loads_every_kernel_from_the_cache(tmp_path):
    cache = tmp_path / "numba"
    _probe(cache)  # compiles (a cold cache of its own)
    before = _cache_files(cache)
    assert before  # the first process wrote the cache here
    stats = _probe(cache)
    assert "cosim.physics.cable.kernels.host_step" in stats
    assert "cosim.flight.hitch.hitch_kinematics" in stats
    assert "cosim.coupling.frame_kernel.coupled_frame" in stats
    compiled = {name: misses for name, (_, misses) in stats.items() if misses}
    assert not compiled, f"recompiled on a warm start: {compiled}"
    assert all(hits > 0 for hits, _ in stats.values())
    assert _cache_files(cache) == before
