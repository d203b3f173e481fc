"""Shared pytest fixtures: an isolated ROS 2 graph per test session, a private context per test.

Every ROS test runs on its own DDS domain (1-100, from the pid; `VSD_TEST_DOMAIN_ID` to choose
one) and only on loopback, so two test runs on one machine, or a user's running nodes (whatever
ROS_DOMAIN_ID their shell exports), never see each other's topics. Domains 1-101 keep Fast DDS's
ports below Linux's ephemeral range.
"""
import os
import time

import pytest

os.environ['ROS_DOMAIN_ID'] = os.environ.get('VSD_TEST_DOMAIN_ID', str(1 + os.getpid() % 100))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')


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
