"""Shared fixtures and hypothesis profiles."""
from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
settings.register_profile("long", max_examples=500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: long runs (big parts, long property runs); `make test-slow` runs them")
    config.addinivalue_line("markers", "occt: needs OCCT (OCP) - the kernel and the stages")


def pytest_collection_modifyitems(config, items):
    import pytest

    for item in items:
        parts = item.path.parts
        if "kernel" in parts or "stages" in parts:
            item.add_marker(pytest.mark.occt)
