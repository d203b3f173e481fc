"""Fixtures for the cross-package tests: the installed executables as processes, and a
test-side node that keeps every message of the topics it listens to.

The root conftest.py gives the private ROS domain, `context`, `executor` and `spin`.
"""
import os
import signal
import subprocess
import time

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
INSTALL = os.path.join(REPO, 'ros2_ws', 'install')


def executable(pkg, exe):
    """Where `ros2 run PKG EXE` finds the installed executable."""
    return os.path.join(INSTALL, pkg, 'lib', pkg, exe)


class Process:
    """An installed executable started in the background; its output goes to a log file."""

    def __init__(self, pkg, exe, args, log_path):
        self.name = f'{pkg}/{exe}'
        self.log_path = log_path
        self._log = open(log_path, 'w')
        self.popen = subprocess.Popen([executable(pkg, exe), *args], stdout=self._log,
                                      stderr=subprocess.STDOUT, env=os.environ.copy())

    @property
    def output(self):
        self._log.flush()
        with open(self.log_path) as f:
            return f.read()

    def wait_for(self, text, timeout, spin=None):
        """Wait until `text` is in the output (True), the process exits or `timeout` s pass.

        `spin()` is called between looks (e.g. to keep a test-side executor running)."""
        deadline = time.monotonic() + timeout
        while text not in self.output:
            if time.monotonic() > deadline or self.popen.poll() is not None:
                return text in self.output
            spin() if spin else time.sleep(0.05)
        return True

    def kill(self, sig=signal.SIGKILL):
        self.popen.send_signal(sig)
        return self.popen.wait(timeout=10)

    def stop(self):
        """SIGINT (the Jazzy shutdown path), then SIGKILL after 10 s; returns the exit code."""
        if self.popen.poll() is None:
            self.popen.send_signal(signal.SIGINT)
            try:
                self.popen.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.popen.kill()
                self.popen.wait()
        self._log.close()
        return self.popen.returncode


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
    """`run_exe(pkg, exe, *args, timeout=30) -> CompletedProcess` with text stdout/stderr."""
    def run(pkg, exe, *args, timeout=30):
        return subprocess.run([executable(pkg, exe), *args], capture_output=True, text=True,
                              timeout=timeout, env=os.environ.copy())
    return run


class Collector:
    """A test-side node that keeps every message of `topics` (name -> type) in `msgs[name]`."""

    def __init__(self, context, topics, name='collector', qos=None):
        import rclpy
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        self.node = rclpy.create_node(name, context=context)
        self.msgs = {}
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
