"""Exceptions that the CLI maps to exit codes (DESIGN.md section 5).

:class:`InputError` and its subclasses are the user's to fix (bad file, key, value, or an
infeasible request under ``--strict``): exit code 2, one line, no traceback. Anything else
escaping a command is an internal failure: exit code 1.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

__all__ = ["EXIT_INTERRUPTED", "InfeasibleError", "InputError", "refuse_or_warn"]


class InputError(ValueError):
    """Bad input: the message is one line naming the key or the cause."""


class InfeasibleError(InputError):
    """A request that the towplane or the cable cannot fulfil, raised under ``--strict``."""


#: Exit code of a job stopped by the user (128 + SIGINT, the shell's convention).
EXIT_INTERRUPTED = 130


def refuse_or_warn(line: str, strict: bool, warn: Callable[[str], None] | None = None) -> None:
    """Refuse an infeasible request under `strict`, else warn and go on.

    Parameters
    ----------
    line : str
        One line saying what is infeasible and why.
    strict : bool
        Raise :class:`InfeasibleError` with `line` (exit code 2).
    warn : callable, optional
        ``warn(text)`` for the warning; default one line on stderr, ``"warning: <line>"``.

    Raises
    ------
    InfeasibleError
        Under `strict`.
    """
    if strict:
        raise InfeasibleError(line)
    if warn is None:
        sys.stderr.write(f"warning: {line}\n")
        sys.stderr.flush()
    else:
        warn(line)
