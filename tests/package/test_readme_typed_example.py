"""The README's Python example without a scenario file: plan a transition and fly it from typed objects.

The block runs in a fresh interpreter, so that the test also sees that no ``cosim.app`` module
(scenarios, jobs, CLI) was needed.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[2] / "README.md"


@pytest.mark.jsbsim
def test_readme_typed_example_plans_and_flies_a_transition():
    text = README.read_text()
    block = re.search(
        r"### Planning and flying without a scenario file.*?```python\n(.*?)```", text, re.S
    ).group(1)
    code = block + "\nimport sys\nprint(sorted(m for m in sys.modules if m.startswith('cosim.app')))\n"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.strip().splitlines()
    assert lines[0].startswith("plan feasible: True")
    replay_error = float(re.search(r"replay error ([\d.e+-]+) m", lines[0]).group(1))
    assert replay_error < 1e-3
    assert lines[1].startswith("completed")
    assert float(re.search(r"within ([\d.]+) m", lines[1]).group(1)) < 0.5
    assert lines[-1] == "[]"
