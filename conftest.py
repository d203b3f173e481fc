"""Shared pytest fixtures: an isolated ROS 2 graph per test session, a private context per test.

Every ROS test runs on its own DDS domain (derived from the pid) and only on loopback, so two
test runs on one machine, or a user's running nodes, never see each other's topics.
"""
import os
import time

import pytest

os.environ.setdefault('ROS_DOMAIN_ID', str(100 + os.getpid() % 100))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
os.environ.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')

REPO = os.path.dirname(os.path.abspath(__file__))
CONFIG_DIR = os.path.join(REPO, 'config')


@pytest.fixture
def context():
    """A private rclpy Context, initialised for this test and shut down after it."""
    import rclpy
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


@pytest.fixture
def executor(context):
    """An EventsExecutor on the test's context (the fastest executor in lockstep)."""
    from rclpy.experimental import EventsExecutor
    ex = EventsExecutor(context=context)
    yield ex
    ex.shutdown()


def spin_until(executor, condition, timeout, step=0.01):
    """Spin `executor` until `condition()` is true or `timeout` s of wall time pass.

    Returns the final value of `condition()`, so `assert spin_until(...)` fails on a timeout.
    """
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return condition()
        executor.spin_once(timeout_sec=step)
    return True


@pytest.fixture
def spin():
    return spin_until
