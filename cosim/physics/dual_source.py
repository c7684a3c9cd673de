"""One source, two paths: a module's numba kernels and the same source run as plain Python.

A module that compiles its kernels with numba (:mod:`cosim.physics.cable.kernels`,
:mod:`cosim.flight.autopilot_law`) keeps a readable reference path by being executed a second
time as a separate module with ``_REFERENCE_MODE`` set, where its ``_jit`` decorator is the
identity. The tests compare the two paths; nothing is written twice.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Iterable, Mapping
from types import SimpleNamespace
from typing import Any


def compiled_and_reference(
    module_globals: Mapping[str, Any], reference_name: str, names: Iterable[str]
) -> tuple[SimpleNamespace, SimpleNamespace]:
    """The named functions of a module as compiled, and as the same source run as plain Python.

    Parameters
    ----------
    module_globals : mapping
        The calling module's ``globals()``.
    reference_name : str
        The module name of the plain-Python execution (e.g. ``"cosim.flight._autopilot_law_reference"``).
    names : iterable of str
        The functions (and constants) to expose.

    Returns
    -------
    compiled, reference : SimpleNamespace
        The functions of the calling module, and of its second execution with
        ``_REFERENCE_MODE = True``. In that second execution both are its own (plain) functions.
    """
    names = tuple(names)
    compiled = SimpleNamespace(**{name: module_globals[name] for name in names})
    if module_globals.get("_REFERENCE_MODE"):
        return compiled, compiled
    spec = importlib.util.spec_from_file_location(reference_name, module_globals["__file__"])
    module = importlib.util.module_from_spec(spec)
    module._REFERENCE_MODE = True
    spec.loader.exec_module(module)
    return compiled, SimpleNamespace(**{name: getattr(module, name) for name in names})
