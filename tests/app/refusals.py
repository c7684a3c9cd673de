"""What the CLI tests of tests/app share: a refusal's checks, a small sweep, a file writer."""

from __future__ import annotations

import time
from pathlib import Path

from cosim.app import cli

#: A one-case equilibrium sweep (the cheapest job a sweep can run).
EQ_SWEEP = (
    'name = "one"\nscenario = "paper_orbit.toml"\nmode = "equilibrium"\n[grid]\n"path.period_s" = [32.0]\n'
)


def refused(args: list[str], capsys) -> str:
    """Run the CLI; assert exit 2 with one line and no traceback, within 30 s; return the line."""
    start = time.monotonic()
    code = cli.main(args)
    elapsed = time.monotonic() - start
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("cosim: error: ") and "Traceback" not in err, err
    assert elapsed < 30.0
    return lines[0]


def write_file(path: Path, text: str) -> Path:
    """Write `text` to `path` and return the path."""
    path.write_text(text)
    return path
