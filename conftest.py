"""Shared pytest fixtures: an isolated ROS 2 graph per test session, a private context per test.

Every ROS test runs on its own DDS domain (1-100, from the pid; `VSD_TEST_DOMAIN_ID` to choose
one) and only on loopback, so two test runs on one machine, or a user's running nodes (whatever
ROS_DOMAIN_ID their shell exports), never see each other's topics. Domains 1-101 keep Fast DDS's
ports below Linux's ephemeral range.

Deadlines scale with the machine: the session measures the bare loop once (tests/harness.py:
`measure_slowness`), pytest's header prints the factor, and `spin`, the processes' waits and
`harness.scaled(s)` multiply every timeout by it, so a slower machine waits longer instead
of failing.
"""
import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), 'tests'))
import harness  # noqa: E402  (shared with bench/)
from harness import spin_until  # noqa: E402

os.environ['ROS_DOMAIN_ID'] = os.environ.get('VSD_TEST_DOMAIN_ID', str(1 + os.getpid() % 100))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')

_measured = None     # (steps/s, reference steps/s) of harness.measure_slowness, None if given


def pytest_configure(config):
    """Measure the machine once per session (before collection, so the header can say it):
    every wait's deadline, and pytest-timeout's per-test limit, scale by harness.slowness.
    VSD_TEST_SLOWNESS=F sets the factor instead (child pytest runs inherit the measured one)."""
    global _measured
    given = os.environ.get('VSD_TEST_SLOWNESS')
    if given:
        harness.slowness = max(1.0, float(given))
    else:
        harness.slowness, *_measured = harness.measure_slowness()
        os.environ['VSD_TEST_SLOWNESS'] = f'{harness.slowness:.3f}'


def pytest_report_header(config):
    if _measured is None:
        how = 'from VSD_TEST_SLOWNESS'
    elif _measured[0] is None:
        how = 'no bare_loop_steps_per_s in bench/latest.json to compare with'
    else:
        how = f'bare loop {_measured[0]:,.0f} steps/s against {_measured[1]:,.0f} in bench/latest.json'
    return f'vsd: slowness {harness.slowness:.2f} ({how}): every wait\'s deadline x {harness.slowness:.2f}'


def pytest_collection_modifyitems(config, items):
    """pytest.ini's `timeout` (per test) scales like every other deadline."""
    limit = float(config.getini('timeout') or 0)
    if limit and harness.slowness > 1.0:
        for item in items:
            if item.get_closest_marker('timeout') is None:
                item.add_marker(pytest.mark.timeout(harness.scaled(limit)))


@pytest.fixture(scope='session')
def slowness():
    """How much slower this machine is than the reference (>= 1): a wait's deadline factor."""
    return harness.slowness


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


@pytest.fixture
def spin():
    return spin_until
