"""The ``[path]`` commands, now :mod:`cosim.planning.commands` (this name kept for old imports)."""

from cosim.planning.commands import *  # noqa: F403
from cosim.planning.commands import __all__  # noqa: F401
