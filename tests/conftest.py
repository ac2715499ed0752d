"""Shared test settings: hypothesis profile sized for CI's 2 cores, and the Blender fixtures."""

import pathlib
import sys

import pytest
from hypothesis import HealthCheck, settings

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

# One definition of the Blender fixtures, so a session running tests/blender and tests/render
# together registers the add-on once (bpy is imported only when a test asks for them).
from bpy_session import addon, exit_at_shutdown, scene  # noqa: E402,F401  (addon, scene: fixtures)


@pytest.hookimpl(wrapper=True)
def pytest_sessionfinish(session):
    """The session fixture has unregistered the add-on and pytest is about to print its
    summary: on the bpy 4.x wheels (a segfault or a deadlock in their exit code) the process
    then ends with pytest's own exit status once Python starts shutting down."""
    result = yield
    exit_at_shutdown(session)
    return result


settings.register_profile(
    "ci", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("ci")
