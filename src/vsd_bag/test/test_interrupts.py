"""Ctrl-C while a bag is written. Python's own handler raises KeyboardInterrupt at any bytecode,
and one inside a write tears the chunk (the pinned mcap Writer indexes a message before it
writes it: what CI once caught); under ``vsd_ros.signals.stop_on_signals`` (how ``record`` and
``demo`` take Ctrl-C) the signal only asks to stop, so every write completes."""
import signal
import time

import numpy as np
import pytest

from vsd_bag.reader import BagError, BagReader
from vsd_bag.writer import BagWriter, _DirectStream
from vsd_ros.signals import stop_on_signals
from harness import scaled

N = 40              # messages written before the signal arrives inside the next one
TOPIC = '/joint_states'


@pytest.fixture
def default_sigint():
    """Python's own SIGINT handler (KeyboardInterrupt at once) for the test, then restored."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def _signal_inside(monkeypatch, target, attribute, when):
    """Raise SIGINT in this process at the start of the first call of target.attribute for
    which ``when(call number, *args)`` is true (the handler runs there, before the work)."""
    original = getattr(target, attribute)
    calls, done = [0], []

    def wrapped(*args, **kwargs):
        calls[0] += 1
        if not done and when(calls[0], *args):
            done.append(calls[0])
            signal.raise_signal(signal.SIGINT)
        return original(*args, **kwargs)
    monkeypatch.setattr(target, attribute, wrapped)
    return done


def _nth(n):
    return lambda call, *args: call == n


def _chunk(call, stream, data):
    return bytes(data[:1]) == b'\x06'   # a Chunk record (opcode 0x06)


def _record(path, make, stop=None, n=4 * N, chunk_interval=1.0):
    """Write messages 1..n the way the recorder does: stop at the first write after a stop
    request or at a KeyboardInterrupt out of write(); close. Returns the bytes of every
    write() that was entered."""
    bag = BagWriter(path, chunk_interval=chunk_interval)
    channel = bag.add_topic(TOPIC, 'sensor_msgs/msg/JointState')
    entered = []
    try:
        for k in range(1, n + 1):
            if stop:
                break
            entered.append(make(k))
            bag.write(channel, k * 1_000_000, entered[-1])
    except KeyboardInterrupt:
        pass
    bag.close()
    return entered


def _read_all(path):
    with BagReader(path) as r:
        times, cols = r.columns(TOPIC, ['position'])
        datas = [bytes(d) for _, _, d in r.messages([TOPIC])]
        return times, cols, datas, r.message_count


def test_without_the_stop_request_a_signal_inside_a_write_corrupts_the_bag(
        default_sigint, monkeypatch, tmp_path, definitions, make_joint_state):
    """The hazard (if a newer mcap orders its writes safely, this test says so)."""
    from mcap.records import Message
    done = _signal_inside(monkeypatch, Message, 'write', _nth(N + 1))
    entered = _record(tmp_path / 'torn', lambda k: make_joint_state(definitions.typestore, k))
    assert done and len(entered) == N + 1
    with pytest.raises(BagError, match='corrupt chunk'):
        _read_all(tmp_path / 'torn')


@pytest.mark.parametrize('where', ['message record', 'chunk on its way to the OS'])
def test_a_signal_inside_a_write_only_asks_to_stop(
        where, monkeypatch, tmp_path, definitions, make_joint_state):
    from mcap.records import Message
    if where == 'message record':
        done = _signal_inside(monkeypatch, Message, 'write', _nth(N + 1))
        interval = 1.0
    else:   # the first chunk closes at 20 ms of log time: inside the write of message 21
        done = _signal_inside(monkeypatch, _DirectStream, 'write', _chunk)
        interval = 0.02
    with stop_on_signals() as stop:
        entered = _record(tmp_path / 'bag', lambda k: make_joint_state(definitions.typestore, k),
                          stop, chunk_interval=interval)
    assert done and stop.requested and stop.signal == signal.SIGINT
    times, cols, datas, count = _read_all(tmp_path / 'bag')
    # The write the signal arrived in completed; the next one was not started.
    assert len(entered) < 4 * N
    assert datas == entered and count == len(entered) == len(times)
    assert np.array_equal(times, np.arange(1, len(entered) + 1) * 1_000_000)
    assert cols['position'].shape == (len(entered), 7)
    assert (tmp_path / 'bag' / 'metadata.yaml').is_file()


def test_a_signal_inside_close_leaves_a_complete_bag(monkeypatch, tmp_path, definitions,
                                                     make_joint_state):
    with stop_on_signals() as stop:
        bag = BagWriter(tmp_path / 'bag')
        channel = bag.add_topic(TOPIC, 'sensor_msgs/msg/JointState')
        for k in range(1, N + 1):
            bag.write(channel, k * 1_000_000, make_joint_state(definitions.typestore, k))
        done = _signal_inside(monkeypatch, _DirectStream, 'write', _nth(1))
        bag.close()
    assert done and stop.requested
    times, _, _, count = _read_all(tmp_path / 'bag')
    assert count == len(times) == N
    assert (tmp_path / 'bag' / 'metadata.yaml').is_file()


def test_repeated_signals_never_raise_and_handlers_stay_while_stopping():
    """A second and third signal (ros2 launch forwards the terminal's SIGINT) only count:
    an exception raised there would land inside rclpy's C++ callbacks and abort the process."""
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    try:
        with stop_on_signals() as stop:
            signal.raise_signal(signal.SIGTERM)
            assert stop.requested and stop.signal == signal.SIGTERM
            signal.raise_signal(signal.SIGINT)      # no KeyboardInterrupt
            signal.raise_signal(signal.SIGINT)
            assert stop.count == 3 and stop.signal == signal.SIGTERM
        # The process is stopping: from here on the signals are ignored (not reset to the
        # default action by Python's finalization, which would kill the process mid-teardown).
        assert signal.getsignal(signal.SIGINT) == signal.getsignal(signal.SIGTERM) == signal.SIG_IGN
        signal.raise_signal(signal.SIGINT)
    finally:
        signal.signal(signal.SIGINT, before[0])
        signal.signal(signal.SIGTERM, before[1])


def test_handlers_are_restored_when_no_stop_was_requested():
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with stop_on_signals() as stop:
        assert signal.getsignal(signal.SIGINT) != before[0]
    assert not stop and (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


def test_a_late_signal_forces_the_exit_without_an_exception():
    import subprocess
    import sys
    code = ('import os, signal, time\n'
            'from vsd_ros.signals import stop_on_signals\n'
            'with stop_on_signals(force_after=0.05) as stop:\n'
            '    os.kill(os.getpid(), signal.SIGINT); time.sleep(0.2)\n'
            '    os.kill(os.getpid(), signal.SIGTERM); time.sleep(5)\n'
            'print("not forced")\n')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=scaled(30))
    assert out.returncode == 128 + signal.SIGTERM, out
    assert 'forced stop' in out.stderr and 'Traceback' not in out.stderr


def test_a_stop_that_hangs_past_its_deadline_ends_with_the_stacks():
    """One Ctrl-C, then the clean stop hangs (no second signal comes): with a deadline the
    process still ends, exit 128 + SIGINT, printing where every thread was; a stop that
    finishes in time cancels it (the process lives on past the deadline and exits 0)."""
    import subprocess
    import sys
    hang = ('import os, signal, time\n'
            'from vsd_ros.signals import stop_on_signals\n'
            'def stuck_in_close(): time.sleep(30)\n'
            'with stop_on_signals(deadline=0.5) as stop:\n'
            '    os.kill(os.getpid(), signal.SIGINT)\n'
            '    while not stop: time.sleep(0.01)\n'
            '    stuck_in_close()\n'
            'print("not forced")\n')
    t0 = time.monotonic()
    out = subprocess.run([sys.executable, '-c', hang], capture_output=True, text=True, timeout=scaled(30))
    assert out.returncode == 128 + signal.SIGINT, out
    assert time.monotonic() - t0 < scaled(20.0)
    assert 'forced stop: still stopping 0.5 s after signal 2' in out.stderr, out.stderr
    assert 'stuck_in_close' in out.stderr and 'not forced' not in out.stdout
    in_time = hang.replace('    stuck_in_close()\n', '').replace('print("not forced")',
                                                                     'time.sleep(1.0); print("done")')
    out = subprocess.run([sys.executable, '-c', in_time], capture_output=True, text=True, timeout=scaled(30))
    assert out.returncode == 0 and out.stdout.strip() == 'done', out
