"""The ``jsbsim`` package, imported with its console banner silenced (docs/architecture.md section 8).

``JSBSIM_DEBUG`` must be set before the first import of ``jsbsim``: every module of the flight
layer takes ``jsbsim`` from here.
"""

from __future__ import annotations

import os

os.environ.setdefault("JSBSIM_DEBUG", "0")
import jsbsim  # noqa: E402  (JSBSIM_DEBUG must be set before the import)

__all__ = ["jsbsim"]
