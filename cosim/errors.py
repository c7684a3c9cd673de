"""Exceptions that the CLI maps to exit codes (DESIGN.md section 5).

:class:`InputError` and its subclasses are the user's to fix (bad file, key, value, or an
infeasible request under ``--strict``): exit code 2, one line, no traceback. Anything else
escaping a command is an internal failure: exit code 1.
"""


class InputError(ValueError):
    """Bad input: the message is one line naming the key or the cause."""


class InfeasibleError(InputError):
    """A request that the towplane or the cable cannot fulfil, raised under ``--strict``."""
