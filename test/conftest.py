"""Fixtures shared by the test modules."""
from __future__ import annotations

import pytest


@pytest.fixture(scope="module")
def ros(request):
    """An rclpy context with a spinning executor on the module's own ROS_DOMAIN_ID
    (ros_fixtures.domain_id), closed after the module."""
    from ros_fixtures import Ros, domain_id   # rclpy only for the modules that use DDS

    context = Ros(domain_id(request.module.__name__))
    yield context
    context.close()
