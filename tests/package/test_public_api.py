"""The public Python API: every exported name resolves, the physics layer imports alone, the README's
Python example runs and tells the truth about the baseline."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

import cosim

README = Path(__file__).resolve().parents[2] / "README.md"


def test_every_public_name_resolves():
    assert cosim.__all__
    for name in cosim.__all__:
        assert getattr(cosim, name) is not None, name
    with pytest.raises(AttributeError):
        cosim.no_such_name  # noqa: B018


def test_the_physics_layer_imports_without_jsbsim_control_or_matplotlib():
    code = (
        "import sys, cosim.physics.cable, cosim.physics.equilibrium, cosim.physics.atmosphere\n"
        "print(sorted(m for m in ('jsbsim', 'control', 'matplotlib') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


@pytest.mark.jsbsim
def test_readme_python_example_runs(capsys):
    text = README.read_text()
    block = re.search(r"### From Python.*?```python\n(.*?)```", text, re.S).group(1)
    exec(compile(block, "README.md", "exec"), {})
    lines = capsys.readouterr().out.splitlines()
    # The paper's 20-link lumped equilibrium of the paper orbit (README table: 9.973 m, 232.9 N).
    drogue, tension = (float(x) for x in re.findall(r"([\d.]+) (?:m|N)", lines[0]))
    assert drogue == pytest.approx(9.973, abs=5e-3)
    assert tension == pytest.approx(232.9, abs=0.5)
    assert lines[1].startswith("transition feasible: True")
    assert lines[2].startswith("completed")
