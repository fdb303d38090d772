"""Shared fixtures: a fresh kernel for every test, paths to the NEST reference data."""

from __future__ import annotations

from pathlib import Path

import pytest

import spikesim

REFERENCE_DIR = Path(__file__).parent / "data" / "nest-3.10"


@pytest.fixture(autouse=True)
def _reset_kernel() -> None:
    spikesim.ResetKernel()


@pytest.fixture
def reference_dir() -> Path:
    """Folder with the NEST 3.10 reference data and the scripts that made it."""
    return REFERENCE_DIR
