"""What the tests and the benchmarks share: the installed executables as processes, a spin
loop with a deadline, and a busy loop on every core (the overload of a slow, shared machine).

tests/conftest.py makes fixtures of these; bench/bench.py imports them the same way
(`sys.path` gets this directory), so the benchmark runs the nodes exactly as the tests do.
"""
import contextlib
import os
import signal
import subprocess
import sys
import time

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


@contextlib.contextmanager
def busy_loops(seconds, per_core=1):
    """`per_core` busy-loop processes per core for at most `seconds` (each ends itself; killed
    on exit)."""
    code = f'import time\nt = time.monotonic() + {seconds}\nwhile time.monotonic() < t: pass\n'
    procs = [subprocess.Popen([sys.executable, '-c', code]) for _ in range(per_core * (os.cpu_count() or 2))]
    try:
        yield procs
    finally:
        for p in procs:
            p.kill()
            p.wait()
