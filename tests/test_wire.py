"""vsd_ros.wire and vsd_controller.state_wire against rclpy's own serialization: the bytes the
nodes publish are the messages every other ROS 2 tool reads, and the decoders read any valid
message rclpy writes (padding bytes may differ: Fast DDS leaves them uninitialised)."""
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from vsd_msgs.msg import ControllerState, EffortCommand

from vsd_core import quaternion
from vsd_ros import wire
from vsd_core.arm import BASE_FRAME, JOINT_NAMES

NAMES = list(JOINT_NAMES)
RNG = np.random.default_rng(7)


def _joint_state(names, q, qdot, effort, frame='', sec=12, nanosec=345_000_000):
    m = JointState(name=list(names), position=list(q), velocity=list(qdot), effort=list(effort))
    m.header.frame_id = frame
    m.header.stamp.sec, m.header.stamp.nanosec = sec, nanosec
    return m


@pytest.mark.parametrize('frame', ['', 'base_link', 'odd'])
def test_joint_state_encoder_writes_what_rclpy_reads(frame):
    q, qdot, effort = (RNG.normal(size=7) for _ in range(3))
    data = wire.JointStateEncoder(NAMES, frame).encode(12_345_000_000, q.tolist(), qdot.tolist(), effort.tolist())
    expected = _joint_state(NAMES, q, qdot, effort, frame)
    assert len(data) == len(serialize_message(expected))
    assert deserialize_message(data, JointState) == expected


@pytest.mark.parametrize('names, n, frame', [
    (NAMES, 7, ''), (NAMES[::-1], 7, 'base_link'), (['a', 'bb', 'ccc'], 3, 'x'), ([], 0, ''),
    (NAMES, 6, ''), (NAMES + ['gripper'], 8, 'frame'),
])
def test_joint_state_decoder_reads_what_rclpy_writes(names, n, frame):
    q, qdot = RNG.normal(size=n), RNG.normal(size=max(n - 1, 0))
    m = _joint_state(names, q, qdot, [], frame)
    decoder = wire.JointStateDecoder()
    for _ in range(2):          # the second read takes the cached-names path
        d = decoder.decode(serialize_message(m))
        assert (d.header.stamp.sec, d.header.stamp.nanosec, d.header.frame_id) == (12, 345_000_000, frame)
        assert d.name == list(names)
        assert np.array_equal(d.position, q) and np.array_equal(d.velocity, qdot) and len(d.effort) == 0
    other = _joint_state(NAMES[:2], [1.0, 2.0], [], [])
    assert decoder.decode(serialize_message(other)).name == NAMES[:2]   # the cache follows changes
    same_size = _joint_state(names[::-1], q[::-1], qdot, [], frame)     # other names, same bytes long
    d = decoder.decode(serialize_message(same_size))
    assert decoder.decode(serialize_message(m)).name == list(names)
    assert d.name == list(names)[::-1] and np.array_equal(d.position, q[::-1])


def test_effort_command_round_trip():
    effort = RNG.normal(size=7) * 50
    data = wire.EffortCommandEncoder(NAMES).encode(3, 4_000_000, effort.tolist())
    m = deserialize_message(data, EffortCommand)
    assert list(m.name) == NAMES and np.array_equal(m.effort, effort)
    assert (m.header.stamp.sec, m.header.stamp.nanosec) == (3, 4_000_000)
    c = EffortCommand(name=['joint2', 'joint1'], effort=[float('nan'), 1e300])
    d = wire.EffortCommandDecoder().decode(serialize_message(c))
    assert d.name == ['joint2', 'joint1'] and np.isnan(d.effort[0]) and d.effort[1] == 1e300


@pytest.mark.parametrize('data', [b'', b'\x00\x01\x00\x00', b'\x00\x01\x00\x00' + b'\xff' * 12,
                                  b'\x01\x00\x00\x00' + b'\x00' * 40])
def test_decoders_refuse_what_they_do_not_understand(data):
    for decoder in (wire.JointStateDecoder(), wire.EffortCommandDecoder()):
        with pytest.raises(wire.WireError):
            decoder.decode(data)
    full = serialize_message(_joint_state(NAMES, np.ones(7), np.ones(7), np.ones(7)))
    with pytest.raises(wire.WireError):
        wire.JointStateDecoder().decode(full[:-9])


@pytest.mark.parametrize('orientation_error', ['quaternion', 'euler_zyx'])
def test_controller_state_encoder_matches_the_message_object(context, orientation_error):
    """The node's own check: bytes and object path give the same ControllerState."""
    from rclpy.parameter import Parameter
    from vsd_controller.controller_node import ControllerNode
    node = ControllerNode(context=context, parameter_overrides=[
        Parameter('orientation_error', value=orientation_error)])
    try:
        assert node._state_encoder is not None
        q = node.arm_model.home + 0.1
        x, R = node.arm_model.forward(q)
        xi = quaternion.from_matrix(R)
        out = node.law.compute(q, RNG.normal(size=7), x - 0.02, xi)
        expected = node._state_message(wire.Stamp(5, 6), x - 0.02, xi, out)
        data = node._state_encoder.encode(5, 6, orientation_error, False, x - 0.02, xi, node.law.out,
                                          node._jacobian_condition(out.jacobian_condition))
        assert len(data) == len(serialize_message(expected))
        got = deserialize_message(data, ControllerState)
        assert got == expected and got.header.frame_id == BASE_FRAME
        assert got.orientation_error == orientation_error
    finally:
        node.destroy_node()


def test_decoder_falls_back_on_bytes_it_does_not_understand():
    seen = []
    decode = wire.JointStateDecoder(fallback=lambda data: seen.append(data) or 'fallback')
    assert decode(b'\x00\x00\x00\x00garbage') == 'fallback' and seen == [b'\x00\x00\x00\x00garbage']
    with pytest.raises(wire.WireError):
        wire.EffortCommandDecoder()(b'\x00')


@pytest.mark.parametrize('frame', ['', 'base_link'])
def test_header_stamp_reads_the_stamp_rclpy_wrote(frame):
    m = JointState()
    m.header.frame_id = frame
    m.header.stamp.sec, m.header.stamp.nanosec = 12, 345_678_901
    m.name = list(JOINT_NAMES)
    m.position = [0.1] * 7
    assert wire.header_stamp(serialize_message(m)) == (12, 345_678_901)
    ns = 7 * 1_000_000_000 + 3_000_000
    assert wire.header_stamp(wire.JointStateEncoder(JOINT_NAMES).encode(ns, [0.0] * 7, [0.0] * 7, [0.0] * 7)) == (7, 3_000_000)
    assert wire.header_stamp(b'\x00\x01\x00\x00\x01') is None          # too short
    assert wire.header_stamp(b'\x07' * 16) is None                      # not CDR


@pytest.mark.parametrize('orientation_error', ['quaternion', 'euler_zyx'])
def test_controller_state_bytes_follow_every_state(context, orientation_error):
    """The preallocated ControllerState of state_wire, encoded for successive random states
    (saturated or not, set-point active or not, the set-point changing or the same objects):
    each time the message the object path builds from the same law output, so no value of an
    earlier state survives in the reused bytes."""
    from rclpy.parameter import Parameter
    from vsd_controller.controller_node import ControllerNode
    node = ControllerNode(context=context, parameter_overrides=[
        Parameter('orientation_error', value=orientation_error)])
    try:
        rng = np.random.default_rng(11)
        x, R = node.arm_model.forward(node.arm_model.home)
        setpoint = (x + 0.02, quaternion.from_matrix(R))
        saturated = set()
        for k in range(30):
            if k % 7 == 0:        # a new set-point (new objects); otherwise the same ones
                xi = quaternion.normalize(rng.normal(size=4))
                setpoint = (rng.uniform(-0.3, 0.3, 3), xi)
            q = node.arm_model.home + rng.normal(scale=0.5, size=7)
            values = node.law.evaluate(q, rng.normal(scale=2.0 * (k % 2), size=7), *setpoint)
            out = node.law.output()
            saturated.add(out.saturated)
            stamp = wire.Stamp(k, 1000 * k)
            node._active = setpoint if k % 3 else None
            expected = node._state_message(stamp, *setpoint, out)
            data = node._state_encoder.encode(k, 1000 * k, orientation_error, node._active is not None,
                                              *setpoint, values, node._jacobian_condition(out.jacobian_condition))
            assert deserialize_message(data, ControllerState) == expected, k
        assert saturated == {True, False}
    finally:
        node.destroy_node()


def test_controller_state_without_the_extension_is_the_same_bytes(context, monkeypatch):
    """state_wire's Python path (the extension not built) writes the bytes the compiled
    scatter writes."""
    from vsd_controller import state_wire
    from vsd_controller.controller_node import ControllerNode
    node = ControllerNode(context=context)
    try:
        q = node.arm_model.home + 0.2
        x, R = node.arm_model.forward(q)
        setpoint = (x - 0.03, quaternion.from_matrix(R))
        values = node.law.evaluate(q, RNG.normal(size=7), *setpoint)
        args = (7, 8, 'quaternion', True, *setpoint, values, 0.0)
        compiled = state_wire.ControllerStateEncoder(BASE_FRAME, 7).encode(*args)
        monkeypatch.setattr(state_wire, '_fastlaw', None)
        assert state_wire.ControllerStateEncoder(BASE_FRAME, 7).encode(*args) == compiled
    finally:
        node.destroy_node()
