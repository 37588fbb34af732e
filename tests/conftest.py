"""Test set-up: DDS on loopback before anything can start rclpy, one domain per run.

`turnout_twin.nodes` configures the environment on import (turnout_twin.rosenv); it is
imported here first, so every test and every child process it starts (which inherits
os.environ) stays on loopback. The domain id is the test domain, not the project's
runtime domain, so a demo running on the same machine does not see the tests.
"""
from __future__ import annotations

import os

# one domain per pytest-xdist worker; 60.. are turnout-twin's test domains
_worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0")
os.environ["ROS_DOMAIN_ID"] = os.environ.get("TURNOUT_TWIN_TEST_DOMAIN", str(60 + int(_worker.lstrip("gw") or 0)))

import turnout_twin.nodes  # noqa: E402,F401  - configures DDS before rclpy is imported anywhere

import pytest  # noqa: E402


@pytest.fixture
def ros_context():
    """A fresh rclpy Context per test (never the global one), shut down afterwards."""
    import rclpy
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


@pytest.fixture
def executor(ros_context):
    from rclpy.executors import SingleThreadedExecutor

    ex = SingleThreadedExecutor(context=ros_context)
    yield ex
    for node in list(ex.get_nodes()):
        ex.remove_node(node)
        node.destroy_node()
    ex.shutdown()
