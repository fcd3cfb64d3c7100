"""Fixtures shared by the test modules.

Processes a test starts through ``ros_fixtures.spawn`` are reaped (their whole process
group killed) when the test ends, what a module-scoped fixture started when the module
ends, and anything left when the session ends; if pytest itself dies, its watchdog
process does it (ros_fixtures.Watchdog).

Whatever else the run starts carries its marker (leftovers.mark_this_run: every child
inherits this environment, ``ros_fixtures.node_env`` copies it): a process of the run
still alive when a module or the session ends, however it was started and whoever its
parent now is, fails that module (the session) loudly, naming it, and is killed.

Files: the ROS logs of every node of the run (ROS_LOG_DIR) and hypothesis's storage go
to one temporary directory, removed when the session ends, instead of ~/.ros/log and the
working directory's .hypothesis; tests write their own files under pytest's ``tmp_path``.
"""
from __future__ import annotations

import os
import shutil
import sys
import tempfile
from pathlib import Path

import pytest

import leftovers

leftovers.mark_this_run()
RUN_DIR = Path(tempfile.mkdtemp(prefix="robust_equilibrium_test_"))
os.environ["ROS_LOG_DIR"] = str(RUN_DIR / "ros_log")
os.environ["HYPOTHESIS_STORAGE_DIRECTORY"] = str(RUN_DIR / "hypothesis")


def _fixtures():
    """ros_fixtures when a module has imported it (rclpy is imported only then)."""
    return sys.modules.get("ros_fixtures")


def _processes_left() -> dict[int, str]:
    """The run's processes still alive (killed now), but the watchdog (it outlives
    pytest by design: it ends when pytest's pipe closes)."""
    fixtures = _fixtures()
    watchdog = fixtures.Watchdog.pid() if fixtures else None
    return leftovers.kill_processes_left(exclude={watchdog})


@pytest.fixture(scope="module")
def ros(request):
    """An rclpy context with a spinning executor on the module's own ROS_DOMAIN_ID
    (ros_fixtures.domain_id), closed after the module."""
    from ros_fixtures import Ros, domain_id   # rclpy only for the modules that use DDS

    context = Ros(domain_id(request.module.__name__))
    yield context
    context.close()


@pytest.fixture(autouse=True, scope="session")
def _no_process_outlives_the_session():
    """An error on the session's last test when a process of the run is left at its end."""
    yield
    fixtures = _fixtures()
    if fixtures:
        fixtures.reap_all()
    left = _processes_left()
    assert not left, f"the test run left processes running (killed now): {left}"


@pytest.fixture(autouse=True, scope="module")
def _reap_module_processes(request):
    """Reap what the module started; an error on its last test when a process of the
    run is left after that."""
    fixtures = _fixtures()
    first = fixtures.spawned_so_far() if fixtures else 0
    yield
    fixtures = _fixtures()
    if fixtures:
        fixtures.reap_all(first)
    left = _processes_left()
    assert not left, (f"{request.module.__name__} left processes running (killed now): "
                      f"{left}")


@pytest.fixture(autouse=True)
def _reap_test_processes(request):
    """Kill what the test started and left running; fail the test if it left any."""
    fixtures = _fixtures()
    first = fixtures.spawned_so_far() if fixtures else 0
    yield
    fixtures = _fixtures()
    if fixtures:
        left = fixtures.reap_all(first)
        assert not left, f"the test left processes running (killed now): {left}"


def pytest_sessionfinish(session, exitstatus):
    fixtures = _fixtures()
    if fixtures:
        fixtures.reap_all()


def pytest_unconfigure(config):
    shutil.rmtree(RUN_DIR, ignore_errors=True)
