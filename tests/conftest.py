"""Shared test settings: COSIM_LONG=1 selects the full form of long physics runs."""

from __future__ import annotations

import os

import pytest

LONG = os.environ.get("COSIM_LONG") == "1"


@pytest.fixture
def long_run() -> bool:
    """True when the full (long) form of physics runs is requested."""
    return LONG
