"""Fixtures shared by the test modules.

Processes a test starts through ``ros_fixtures.spawn`` are reaped (their whole process
group killed) when the test ends, what a module-scoped fixture started when the module
ends, and anything left when the session ends; if pytest itself dies, its watchdog
process does it (ros_fixtures.Watchdog).
"""
from __future__ import annotations

import sys

import pytest


def _fixtures():
    """ros_fixtures when a module has imported it (rclpy is imported only then)."""
    return sys.modules.get("ros_fixtures")


@pytest.fixture(scope="module")
def ros(request):
    """An rclpy context with a spinning executor on the module's own ROS_DOMAIN_ID
    (ros_fixtures.domain_id), closed after the module."""
    from ros_fixtures import Ros, domain_id   # rclpy only for the modules that use DDS

    context = Ros(domain_id(request.module.__name__))
    yield context
    context.close()


@pytest.fixture(autouse=True, scope="module")
def _reap_module_processes():
    fixtures = _fixtures()
    first = fixtures.spawned_so_far() if fixtures else 0
    yield
    fixtures = _fixtures()
    if fixtures:
        fixtures.reap_all(first)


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
