"""Shared fixtures: expensive results computed once per test process."""

import os

import pytest

from agents.threads import configure_threads
from drill_env.continuation import compute_diagram
from drill_env.params import preset

# Tests run grouped by module (`--dist loadgroup`, each module its own group), so a
# module's fixtures are built once. These modules share the session's field diagram and
# run on one worker, so it is built once per run rather than once per worker.
SHARED_GROUPS = {
    "tests/continuation/test_diagram.py": "field-diagram",
    "tests/continuation/test_stability_map.py": "field-diagram",
}


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Give every test its module's xdist group (or the shared group above)."""
    for item in items:
        module = item.nodeid.split("::", 1)[0]
        item.add_marker(pytest.mark.xdist_group(SHARED_GROUPS.get(module, module)))


@pytest.fixture(scope="session")
def field_diagram():
    """The field preset's WOB diagram over 0-40 kN (about 10 s; every module shares it)."""
    return compute_diagram(preset("field"), "wob", 0.0, 40000.0)


if int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")) >= (os.cpu_count() or 1):
    # one test worker per core already: threads inside a worker would only contend with
    # the other workers (a busy core stalls a parallel kernel at its barrier). The tests
    # that compare thread counts set their own.
    configure_threads(1)
