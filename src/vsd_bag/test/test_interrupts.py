"""Ctrl-C while a bag is written: under ``interrupts_between_writes`` the KeyboardInterrupt
waits for the write in progress, so the bag closes complete; without it the pinned mcap
Writer leaves a chunk whose index points past its end (what CI once caught)."""
import signal

import numpy as np
import pytest

from vsd_bag.reader import BagError, BagReader
from vsd_bag.writer import BagWriter, interrupts_between_writes

N = 40              # messages written before the interrupt arrives inside the next one
TOPIC = '/joint_states'


@pytest.fixture
def default_sigint():
    """Python's own SIGINT handler (KeyboardInterrupt at once) for the test, then restored."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def _interrupt_inside(monkeypatch, target, attribute, when):
    """Raise SIGINT in this process at the start of the first call of target.attribute for
    which ``when(call number, *args)`` is true."""
    original = getattr(target, attribute)
    calls, done = [0], []

    def wrapped(*args, **kwargs):
        calls[0] += 1
        if not done and when(calls[0], *args):
            done.append(calls[0])
            signal.raise_signal(signal.SIGINT)   # the handler runs here, before the write
        return original(*args, **kwargs)
    monkeypatch.setattr(target, attribute, wrapped)
    return done


def _nth(n):
    return lambda call, *args: call == n


def _chunk(call, stream, data):
    return bytes(data[:1]) == b'\x06'   # a Chunk record (opcode 0x06)


def _write_until_interrupted(path, make, chunk_interval=1.0):
    """Write messages 1.. until a KeyboardInterrupt comes out of write(); close; return the
    bytes of every write() that was entered. ``make(k)``: the bytes of message k."""
    bag = BagWriter(path, chunk_interval=chunk_interval)
    channel = bag.add_topic(TOPIC, 'sensor_msgs/msg/JointState')
    entered = []
    with pytest.raises(KeyboardInterrupt):
        for k in range(1, 10 * N):
            entered.append(make(k))
            bag.write(channel, k * 1_000_000, entered[-1])
    bag.close()
    return entered


def _read_all(path):
    with BagReader(path) as r:
        times, cols = r.columns(TOPIC, ['position'])
        datas = [bytes(d) for _, _, d in r.messages([TOPIC])]
        return times, cols, datas, r.message_count


def test_without_the_guard_an_interrupt_inside_a_write_corrupts_the_bag(
        default_sigint, monkeypatch, tmp_path, definitions, make_joint_state):
    """The hazard the guard exists for (if a newer mcap fixes it, this test says so)."""
    from mcap.records import Message
    _interrupt_inside(monkeypatch, Message, 'write', _nth(N + 1))
    entered = _write_until_interrupted(
        tmp_path / 'torn', lambda k: make_joint_state(definitions.typestore, k))
    assert len(entered) == N + 1
    with pytest.raises(BagError, match='corrupt chunk'):
        _read_all(tmp_path / 'torn')


@pytest.mark.parametrize('where', ['message record', 'chunk on its way to the OS'])
def test_an_interrupt_inside_a_write_waits_for_its_end(
        where, monkeypatch, tmp_path, definitions, make_joint_state):
    from mcap.records import Message
    from vsd_bag.writer import _DirectStream
    if where == 'message record':
        _interrupt_inside(monkeypatch, Message, 'write', _nth(N + 1))
    else:   # the first chunk closes at 20 ms of log time: inside the write of message 21
        _interrupt_inside(monkeypatch, _DirectStream, 'write', _chunk)
    with interrupts_between_writes():
        entered = _write_until_interrupted(
            tmp_path / 'bag', lambda k: make_joint_state(definitions.typestore, k), 0.02)
    times, cols, datas, count = _read_all(tmp_path / 'bag')
    # Every message whose write() was entered is in the bag, byte for byte, the last included.
    assert datas == entered and count == len(entered) == len(times)
    assert np.array_equal(times, np.arange(1, len(entered) + 1) * 1_000_000)
    assert cols['position'].shape == (len(entered), 7)
    assert (tmp_path / 'bag' / 'metadata.yaml').is_file()


def test_an_interrupt_inside_close_waits_for_the_summary(monkeypatch, tmp_path, definitions,
                                                          make_joint_state):
    from vsd_bag.writer import _DirectStream
    with interrupts_between_writes():
        bag = BagWriter(tmp_path / 'bag')
        channel = bag.add_topic(TOPIC, 'sensor_msgs/msg/JointState')
        for k in range(1, N + 1):
            bag.write(channel, k * 1_000_000, make_joint_state(definitions.typestore, k))
        _interrupt_inside(monkeypatch, _DirectStream, 'write', _nth(1))
        with pytest.raises(KeyboardInterrupt):
            bag.close()
    times, _, _, count = _read_all(tmp_path / 'bag')
    assert count == len(times) == N
    assert (tmp_path / 'bag' / 'metadata.yaml').is_file()


def test_an_interrupt_between_writes_is_raised_at_once_and_handlers_are_restored():
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with interrupts_between_writes():
        for sig in (signal.SIGINT, signal.SIGTERM):
            with pytest.raises(KeyboardInterrupt):
                signal.raise_signal(sig)
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
