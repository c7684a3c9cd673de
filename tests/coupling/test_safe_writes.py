"""Files written by cosim never go through a link and never appear half-written (physics.storage)."""

from __future__ import annotations

import numpy as np
import pytest

from cosim.coupling.runlog import RunRecord, write_table
from cosim.physics.storage import atomic_open, write_json


def _link_to_victim(tmp_path, name: str):
    victim = tmp_path / "elsewhere.txt"
    victim.write_text("precious\n")
    link = tmp_path / "out" / name
    link.parent.mkdir()
    link.symlink_to(victim)
    return victim, link


@pytest.mark.parametrize("writer", ["json", "table", "stream"])
def test_a_link_where_a_file_is_written_is_replaced_not_followed(tmp_path, writer):
    victim, link = _link_to_victim(tmp_path, "file")
    if writer == "json":
        write_json(link, {"a": 1})
    elif writer == "table":
        write_table(link, {"t_s": np.arange(3.0)})
    else:
        RunRecord(link, tmp_path / "out" / "shapes.csv").close()
    assert victim.read_text() == "precious\n"
    assert not link.is_symlink() and link.read_text()


def test_an_interrupted_write_leaves_the_old_file_whole_and_no_temporary(tmp_path):
    path = tmp_path / "summary.json"
    write_json(path, {"status": "completed"})
    with pytest.raises(KeyboardInterrupt), atomic_open(path) as handle:
        handle.write('{"status": "half')
        raise KeyboardInterrupt
    assert path.read_text().startswith('{\n  "status": "completed"')
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]
