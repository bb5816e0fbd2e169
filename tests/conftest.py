"""Shared fixtures of the Python test suite."""

from __future__ import annotations

import pytest

import ewfc


@pytest.fixture(params=ewfc.presets.names())
def preset(request: pytest.FixtureRequest) -> ewfc.presets.Preset:
    """Each of the paper's four cases in turn."""
    return ewfc.presets.get(request.param)
