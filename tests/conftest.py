"""Shared fixtures: expensive results computed once per test process."""

import pytest

from drill_env.continuation import compute_diagram
from drill_env.params import preset


@pytest.fixture(scope="session")
def field_diagram():
    """The field preset's WOB diagram over 0-40 kN (about 10 s; every module shares it)."""
    return compute_diagram(preset("field"), "wob", 0.0, 40000.0)
