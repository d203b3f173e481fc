"""Fixtures for the cross-package tests: the installed executables as processes, and a
test-side node that keeps every message of the topics it listens to.

The root conftest.py gives the private ROS domain, `context`, `executor` and `spin`; the
helpers themselves are in tests/harness.py (the benchmarks use them too).
"""
import os
import subprocess
import sys

import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))   # harness: shared with bench/
from harness import Process, executable, scaled  # noqa: E402


@pytest.fixture
def processes(tmp_path):
    """`start(pkg, exe, *args) -> Process`; every process still running is stopped after the test."""
    started = []

    def start(pkg, exe, *args):
        p = Process(pkg, exe, args, tmp_path / f'{exe}-{len(started)}.log')
        started.append(p)
        return p

    yield start
    for p in started:
        p.stop()


@pytest.fixture
def run_exe():
    """`run_exe(pkg, exe, *args, timeout=30) -> CompletedProcess` with text stdout/stderr
    (`timeout` s on the reference machine: scaled to this one)."""
    def run(pkg, exe, *args, timeout=30):
        return subprocess.run([executable(pkg, exe), *args], capture_output=True, text=True,
                              timeout=scaled(timeout), env=os.environ.copy())
    return run


class Collector:
    """A test-side node that keeps every message of `topics` (name -> type) in `msgs[name]`."""

    def __init__(self, context, topics, name='collector', qos=None):
        import rclpy
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        self.node = rclpy.create_node(name, context=context)
        self.msgs = {}
        # The contract of DESIGN §3, written here on its own (not vsd_ros.qos): a late joiner
        # gets the set-point from a reliable, transient-local writer.
        latched = QoSProfile(depth=2, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        deep = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        for topic, msg_type in topics.items():
            self.msgs[topic] = []
            self.node.create_subscription(
                msg_type, topic, self.msgs[topic].append,
                qos or (latched if topic == 'setpoint' else deep))


@pytest.fixture
def collector(context, executor):
    """`collector(topics, **kw) -> Collector`, already added to the test's executor."""
    made = []

    def make(topics, **kw):
        c = Collector(context, topics, name=kw.pop('name', f'collector{len(made)}'), **kw)
        executor.add_node(c.node)
        made.append(c)
        return c
    return make


def pytest_configure(config):
    config.addinivalue_line('markers', 'sim_params(dict): parameter overrides of the sim node under test')
