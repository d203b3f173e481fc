"""A real Ray cluster of several nodes on this machine, started as a user starts one: a head
(`ray start --head --port P`) and more nodes (`ray start --address 127.0.0.1:P`), each its own
`ray start --block` process with its own raylet and object store, from the workspace's .venv
but without the colcon workspace on its path (a fresh node sees only the pinned wheels).

Private to the caller: free ports (GCS, dashboard agent; Ray picks the others), a short private temp
dir (Ray's unix sockets live there), token authentication on with a token of its own
(RAY_AUTH_TOKEN_PATH in that dir, never ~/.ray), and stopped by process group (never
`ray stop`, which would stop every Ray of this user on the machine, other sessions' too).
Shared by tests/test_study_cluster.py and bench/bench_study.py.
"""
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RAY = os.path.join(os.path.dirname(sys.executable), 'ray')


def free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def node_env(extra=None):
    """What a node started from the activated .venv has: no colcon workspace on its path."""
    env = {k: v for k, v in os.environ.items()
           if k not in ('PYTHONPATH', 'AMENT_PREFIX_PATH', 'COLCON_PREFIX_PATH', 'CMAKE_PREFIX_PATH')}
    env.update(extra or {})
    return env


class Node:
    """One `ray start --block` process (and its raylet, object store, workers: its group)."""

    def __init__(self, args, env, log_path):
        self.log_path = log_path
        self._log = open(log_path, 'w')
        self.popen = subprocess.Popen([RAY, 'start', '--block', *args], stdout=self._log,
                                      stderr=subprocess.STDOUT, env=env, start_new_session=True)

    @property
    def output(self):
        self._log.flush()
        with open(self.log_path) as f:
            return f.read()

    def kill(self, sig=signal.SIGKILL):
        """Every process of the node at once (SIGKILL: the node dies as a machine would)."""
        if self.popen.poll() is None:
            try:
                os.killpg(self.popen.pid, sig)
            except ProcessLookupError:
                pass

    def stop(self, timeout=5.0):
        """SIGTERM (`ray start --block` then stops its processes), SIGKILL after ``timeout``."""
        self.kill(signal.SIGTERM)
        try:
            self.popen.wait(timeout)
        except subprocess.TimeoutExpired:
            self.kill(signal.SIGKILL)
            self.popen.wait(10.0)
        try:                                   # whatever the group left behind
            os.killpg(self.popen.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        self._log.close()


class Cluster:
    """A head with ``head_cpus`` CPUs; :meth:`add_node` adds more. ``address``, ``env`` (what
    a driver needs: the token's mode and path) and :meth:`alive_nodes` for the caller."""

    def __init__(self, head_cpus=1):
        self.dir = tempfile.mkdtemp(prefix='vsdray', dir='/tmp')      # short: socket paths
        self.token_path = os.path.join(self.dir, 'token')
        with os.fdopen(os.open(self.token_path, os.O_WRONLY | os.O_CREAT, 0o600), 'w') as f:
            f.write(secrets.token_hex(32))
        self.auth = {'RAY_AUTH_MODE': 'token', 'RAY_AUTH_TOKEN_PATH': self.token_path,
                     'RAY_USAGE_STATS_ENABLED': '0',
                     # a killed node is declared dead after ~3 s, not Ray's ~30 s default
                     'RAY_health_check_period_ms': '1000', 'RAY_health_check_failure_threshold': '3',
                     'RAY_health_check_initial_delay_ms': '1000'}
        self.port = free_port()
        self.address = f'127.0.0.1:{self.port}'
        self.nodes = []
        self.head = self._start(['--head', '--port', str(self.port), '--include-dashboard', 'false'], head_cpus, 'head')

    @property
    def env(self):
        """The environment of a driver of this cluster (the workspace's, plus the token)."""
        return {**os.environ, **self.auth}

    def _start(self, args, cpus, name, extra_env=None):
        node = Node([*args, '--num-cpus', str(cpus), '--temp-dir', os.path.join(self.dir, 'ray'),
                     '--dashboard-agent-listen-port', str(free_port()), '--disable-usage-stats'],
                    node_env({**self.auth, **(extra_env or {})}), os.path.join(self.dir, f'{name}.log'))
        self.nodes.append(node)
        return node

    def add_node(self, cpus=1, name=None, extra_env=None):
        return self._start(['--address', self.address], cpus, name or f'node{len(self.nodes)}', extra_env)

    def alive_nodes(self, timeout=30.0):
        """{node id: is it the head} of the nodes the GCS counts alive (asked by a driver)."""
        code = ('import json, ray; ray.init(address=%r, log_to_driver=False, logging_level="ERROR"); '
                'print(json.dumps({n["NodeID"]: "node:__internal_head__" in n["Resources"] '
                'for n in ray.nodes() if n["Alive"]}))' % self.address)
        out = subprocess.run([sys.executable, '-c', code], env=self.env, capture_output=True, text=True,
                             timeout=timeout)
        if out.returncode != 0:
            return None
        import json
        return json.loads(out.stdout.strip().splitlines()[-1])

    def wait_nodes(self, n, timeout=120.0):
        """Until exactly ``n`` nodes are alive; returns {node id: is head}. AssertionError with
        the nodes' logs after ``timeout`` s."""
        deadline = time.monotonic() + timeout
        nodes = None
        while time.monotonic() < deadline and self.head.popen.poll() is None:
            try:
                nodes = self.alive_nodes()
            except subprocess.TimeoutExpired:
                nodes = None
            if nodes is not None and len(nodes) == n:
                return nodes
            time.sleep(1.0)
        logs = '\n'.join(f'--- {x.log_path}\n{x.output[-2000:]}' for x in self.nodes)
        raise AssertionError(f'{n} Ray nodes not alive within {timeout:g} s (got {nodes})\n{logs}')

    def stop(self):
        for node in reversed(self.nodes):
            node.stop()
        shutil.rmtree(self.dir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()
