"""The compiled CDR codecs (vsd_ros/_wire.c, issue 21) against the Python ones they stand in
for (vsd_ros.wire's encoders and decoders, themselves held to rclpy in test_wire.py): the same
bytes, byte for byte, for the joint names of every shipped arm and the paper's arm; the same
numbers decoded; any other layout left to the Python decoders."""
import importlib
import struct

import numpy as np
import pytest

from vsd_core import description
from vsd_core.arm import JOINT_NAMES
from vsd_ros import robot, wire

RNG = np.random.default_rng(21)
ARMS = {'paper': list(JOINT_NAMES), **{a: list(robot.load({'arm': a}).joint_names)
                                       for a in description.shipped_arms()}}
STAMPS = [(0, 0), (12, 345_000_000), (2**31 - 1, 999_999_999), (-5, 1)]


def test_the_extension_is_built_in_the_installed_tree():
    # a silent fallback to the Python codecs must not pass for the compiled path
    importlib.import_module('vsd_ros._wire')
    assert wire.COMPILED_MISSING is None


def _values(n):
    """Random arrays with the awkward floats too: signed zero, denormal, huge, inf, nan."""
    a = RNG.normal(size=n) * 10.0 ** RNG.integers(-3, 4, size=n)
    special = [-0.0, 5e-324, 1e308, np.inf, -np.inf, np.nan]
    a[RNG.integers(0, n, size=min(n, 2))] = RNG.choice(special, size=min(n, 2))
    return a


@pytest.mark.parametrize('arm', ARMS)
@pytest.mark.parametrize('frame', ['', 'base_link'])
def test_joint_state_bytes_equal_the_python_encoders(arm, frame):
    names = ARMS[arm]
    ref = wire.JointStateEncoder(names, frame)
    fast = wire.compiled(ref)
    for sec, nanosec in STAMPS:
        q, qdot, tau = (_values(len(names)) for _ in range(3))
        expected = ref.encode(sec * 1_000_000_000 + nanosec, q.tolist(), qdot.tolist(), tau.tolist())
        assert fast.encode(sec, nanosec, q, qdot, tau) == expected           # numpy, as MjData's
        assert fast.encode(sec, nanosec, q.tolist(), tuple(qdot), list(tau)) == expected


@pytest.mark.parametrize('arm', ARMS)
def test_effort_command_bytes_equal_the_python_encoders(arm):
    names = ARMS[arm]
    ref = wire.EffortCommandEncoder(names)
    fast = wire.compiled(ref)
    for sec, nanosec in STAMPS:
        tau = _values(len(names))
        expected = ref.encode(sec, nanosec, tau.tolist())
        assert fast.encode(sec, nanosec, tau) == expected
        assert fast.size == len(expected)


def _same(a, b):
    return np.array_equal(np.asarray(a).view(np.uint64), np.asarray(b).view(np.uint64))


@pytest.mark.parametrize('arm', ARMS)
def test_decode_into_reads_the_numbers_the_python_decoders_read(arm):
    names = ARMS[arm]
    n = len(names)
    state, command = wire.JointStateEncoder(names), wire.EffortCommandEncoder(names)
    fast_state, fast_command = wire.compiled(state), wire.compiled(command)
    for sec, nanosec in STAMPS:
        q, qdot, tau = (_values(n) for _ in range(3))
        data = state.encode(sec * 1_000_000_000 + nanosec, q.tolist(), qdot.tolist(), tau.tolist())
        ref, got = [np.full(n, 7.0) for _ in range(3)], [np.full(n, 7.0) for _ in range(3)]
        assert fast_state.decode_into(data, *got) == wire.JointStateDecoder().decode_into(data, *ref)
        assert all(_same(g, r) for g, r in zip(got, ref)) and _same(got[0], q) and _same(got[2], tau)
        data = command.encode(sec, nanosec, tau.tolist())
        ref, got = np.zeros(n), np.zeros(n)
        assert fast_command.decode_into(bytearray(data), got) == wire.EffortCommandDecoder().decode_into(data, ref)
        assert _same(got, ref) and _same(got, tau)


def test_other_layouts_are_left_to_the_python_decoders():
    names = ARMS['paper']
    fast = wire.compiled(wire.EffortCommandEncoder(names))
    tau = np.arange(7.0)
    out = np.full(7, -1.0)
    others = [
        wire.EffortCommandEncoder(names[::-1]).encode(1, 2, tau.tolist()),        # other order
        wire.EffortCommandEncoder(names, 'base_link').encode(1, 2, tau.tolist()),  # other frame
        wire.EffortCommandEncoder(['joint1', 'joint2', 'joint3', 'joint4', 'joint5', 'joint6', 'jointX'])
        .encode(1, 2, tau.tolist()),                                               # same size, a name differs
        wire.EffortCommandEncoder(names[:6]).encode(1, 2, tau[:6].tolist()),       # fewer joints
        wire.EffortCommandEncoder(names).encode(1, 2, tau.tolist())[:-1],          # truncated
        b'\x00\x00' + wire.EffortCommandEncoder(names).encode(1, 2, tau.tolist())[2:],   # big endian
        b'',
    ]
    for data in others:
        assert fast.decode_into(data, out) is None
        assert np.all(out == -1.0)                   # nothing written
    # the Python decoder still reads the valid ones (its own layout per message)
    assert wire.EffortCommandDecoder().decode(others[0]).name == names[::-1]


def test_bad_arguments_are_refused_with_a_clear_error():
    names = ARMS['paper']
    fast = wire.compiled(wire.EffortCommandEncoder(names))
    with pytest.raises(ValueError, match='expected 7 values, got 6'):
        fast.encode(1, 2, np.zeros(6))
    with pytest.raises(TypeError):
        fast.encode(1, 2, ['a'] * 7)
    with pytest.raises(OverflowError):
        fast.encode(2**31, 0, np.zeros(7))
    with pytest.raises(struct.error):             # the Python encoder refuses the same stamp
        wire.EffortCommandEncoder(names).encode(2**31, 0, [0.0] * 7)
    data = fast.encode(1, 2, np.zeros(7))
    with pytest.raises(ValueError, match='float64'):
        fast.decode_into(data, np.zeros(7, dtype=np.float32))
    with pytest.raises(ValueError, match='float64'):
        fast.decode_into(data, np.zeros(6))
