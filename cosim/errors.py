"""Exceptions that the CLI maps to exit codes (docs/architecture.md section 6).

:class:`InputError` and its subclasses are the user's to fix (bad file, key, value, or an
infeasible request under ``--strict``): exit code 2, one line, no traceback. Anything else
escaping a command is an internal failure: exit code 1.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

__all__ = ["EXIT_INTERRUPTED", "InfeasibleError", "InputError", "refuse_or_warn", "stderr_line"]


class InputError(ValueError):
    """Bad input: the message is one line naming the key or the cause."""


class InfeasibleError(InputError):
    """A request that the towplane or the cable cannot fulfil, raised under ``--strict``."""


#: Exit code of a job stopped by the user (128 + SIGINT, the shell's convention).
EXIT_INTERRUPTED = 130


def refuse_or_warn(
    line: str, strict: bool, log: Callable[[str], None] | None = None, *, going_on: str = ""
) -> None:
    """Refuse an infeasible request under `strict`, else warn and go on: the one rule and its one message.

    Parameters
    ----------
    line : str
        One line saying what is infeasible and why (the error's message under `strict`).
    strict : bool
        Raise :class:`InfeasibleError` with `line` (exit code 2).
    log : callable, optional
        Where the warning goes (default one line on stderr): ``"warning: <line><going_on>"``.
    going_on : str
        What happens instead, appended to the warning (e.g. ``"; flying it anyway"``).

    Raises
    ------
    InfeasibleError
        Under `strict`.
    """
    if strict:
        raise InfeasibleError(line)
    (log or stderr_line)(f"warning: {line}{going_on}")


def stderr_line(message: str) -> None:
    """Write `message` as one line on stderr, flushed (the default log of the layers below the app)."""
    sys.stderr.write(message + "\n")
    sys.stderr.flush()
