"""Fixtures for the optional shared data (fast mode is set in the root conftest.py)."""

from __future__ import annotations

import pytest

from agbot_lite.config import crbd_dir, shared_dir


@pytest.fixture(scope="session")
def shared():
    """Path of ``../shared``; skips the test with the reason when it is absent."""
    path = shared_dir()
    if path is None:
        pytest.skip("needs ../shared (the reference data beside the repo); set AGBOT_SHARED")
    return path


@pytest.fixture(scope="session")
def crbd():
    """A CRBD-format folder (``images/``, ``gt/``); skips when none is available."""
    path = crbd_dir()
    if path is None:
        pytest.skip("needs the Crop Row Benchmark Dataset: ../shared/data/crbd-dev or AGBOT_CRBD")
    return path


@pytest.fixture(scope="session")
def thesis_values(shared):
    """The thesis's numbers (printed and verified), from ../shared/reference."""
    from agbot_lite.datasets.shared import thesis_values

    return thesis_values()
