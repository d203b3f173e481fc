"""vsd_ros.cdr without ROS: one layout per message serves the encoder, the one-message decoder
and the columnar decoder, whether it comes from given strings and lengths (the encoders) or
from an example message (the bag reader); checked against rosbags' own CDR serializer."""
import subprocess
import sys

import numpy as np
import pytest

from vsd_ros import cdr, msgdefs
from harness import scaled

JOINTS = [f'joint{i}' for i in range(1, 8)]
TORQUES = ('tau', 'tau_position', 'tau_orientation', 'tau_damping', 'tau_gravity', 'tau_posture')


@pytest.fixture(scope='module')
def store():
    definitions = msgdefs.Definitions()
    for t in ('sensor_msgs/msg/JointState', 'vsd_msgs/msg/ControllerState', 'tf2_msgs/msg/TFMessage'):
        definitions.ensure(t)
    return definitions.typestore


def _joint_state(store, k, names=JOINTS, frame=''):
    T = store.types
    n = len(names)
    msg = T['sensor_msgs/msg/JointState'](
        header=T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=k, nanosec=7 * k),
                                        frame_id=frame),
        name=list(names), position=np.arange(n) + 0.5 * k, velocity=-np.arange(n) - k,
        effort=np.full(n, 1e3 * k))
    return msg, bytes(store.serialize_cdr(msg, 'sensor_msgs/msg/JointState'))


@pytest.mark.parametrize('names, frame', [(JOINTS, ''), (['a', 'bb', 'ccc'], 'base_link'), ([], 'x')])
def test_given_and_example_layouts_agree_and_pack_what_rosbags_writes(store, names, frame):
    msg, data = _joint_state(store, 3, names, frame)
    n = len(names)
    given = cdr.layout(store, 'sensor_msgs/msg/JointState', strings={'header.frame_id': frame, 'name': names},
                       lengths={'position': n, 'velocity': n, 'effort': n})
    example = cdr.layout(store, 'sensor_msgs/msg/JointState', data)
    assert (given.size, given.fields, given.strings, given.fixed) == (
        example.size, example.fields, example.strings, example.fixed)
    assert given.strings == {'header.frame_id': frame, 'name': list(names)}
    pack = given.packer(['header.stamp.sec', 'header.stamp.nanosec', 'position', 'velocity', 'effort']).pack
    ours = pack(3, 21, msg.position.tolist(), msg.velocity.tolist(), msg.effort.tolist())
    # Equal as messages and in length (rosbags, like rclpy, leaves padding bytes as they come).
    assert len(ours) == len(data)
    back = store.deserialize_cdr(ours, 'sensor_msgs/msg/JointState')
    assert (back.header.stamp.sec, back.header.stamp.nanosec, back.header.frame_id, back.name) == (
        3, 21, frame, list(names))
    for field in ('position', 'velocity', 'effort'):
        np.testing.assert_array_equal(getattr(back, field), getattr(msg, field))
    assert given.matches(data) and example.matches(ours)
    values = given.numbers.unpack_from(data)
    for path, value in (('header.stamp.sec', 3), ('header.stamp.nanosec', 21), ('position', msg.position)):
        start, stop = given.index[path]
        got = values[start] if stop is None else values[start:stop]
        np.testing.assert_array_equal(got, value)


def test_columnar_decode_of_packed_messages(store):
    lay = cdr.layout(store, 'sensor_msgs/msg/JointState', _joint_state(store, 0)[1])
    rows = np.array([np.frombuffer(_joint_state(store, k)[1], np.uint8) for k in range(50)])
    out = lay.allocate(50, ['header.stamp.sec', 'position', 'effort'])
    lay.decode_into(rows, out)
    np.testing.assert_array_equal(out['header.stamp.sec'], np.arange(50))
    np.testing.assert_array_equal(out['position'], np.arange(7)[None, :] + 0.5 * np.arange(50)[:, None])
    np.testing.assert_array_equal(out['effort'][:, 3], 1e3 * np.arange(50))
    other = np.frombuffer(_joint_state(store, 1, JOINTS[::-1])[1], np.uint8)   # same size, other names
    assert not lay.matches(other.tobytes())
    with pytest.raises(cdr.LayoutError, match='other strings'):
        lay.decode_into(np.vstack((rows[:3], other)), lay.allocate(4))


def test_controller_state_run_of_doubles_and_torque_arrays(store):
    """The run pose.position.x .. dissipation is 47 contiguous float64 (what state_wire packs)."""
    T = store.types
    lay = cdr.layout(store, 'vsd_msgs/msg/ControllerState',
                     strings={'header.frame_id': 'base_link', 'orientation_error': 'euler_zyx'},
                     lengths={t: 7 for t in TORQUES})
    doubles = list(np.arange(47) * 0.25)
    taus = [list(np.arange(7) + 10 * j) for j in range(6)]
    pack = lay.packer(['header.stamp.sec', 'header.stamp.nanosec', 'setpoint_active',
                       ('pose.position.x', 'dissipation'), *TORQUES, 'saturated']).pack
    data = pack(5, 6, True, doubles, *taus, True)
    msg = store.deserialize_cdr(data, 'vsd_msgs/msg/ControllerState')
    assert (msg.header.stamp.sec, msg.header.frame_id, msg.orientation_error) == (5, 'base_link', 'euler_zyx')
    assert msg.setpoint_active and msg.saturated
    assert (msg.pose.position.x, msg.pose.orientation.w, msg.dissipation) == (0.0, 6 * 0.25, 46 * 0.25)
    np.testing.assert_array_equal(msg.tau_posture, taus[5])
    assert T  # the typestore knows the type
    with pytest.raises(cdr.LayoutError, match='lies between'):
        lay.packer([('pose.position.x', 'tau')])


def test_sequences_of_messages_and_missing_variable_parts(store):
    lay = cdr.layout(store, 'tf2_msgs/msg/TFMessage', lengths={'transforms': 2}, strings={
        'transforms[0].header.frame_id': 'base_link', 'transforms[0].child_frame_id': 'link1',
        'transforms[1].header.frame_id': 'link1', 'transforms[1].child_frame_id': 'link2'})
    pack = lay.packer(['transforms[0].header.stamp.sec',
                       ('transforms[1].transform.translation.x', 'transforms[1].transform.rotation.w')]).pack
    msg = store.deserialize_cdr(pack(9, [1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0]), 'tf2_msgs/msg/TFMessage')
    assert [t.child_frame_id for t in msg.transforms] == ['link1', 'link2']
    assert msg.transforms[0].header.stamp.sec == 9 and msg.transforms[1].transform.translation.z == 3.0
    with pytest.raises(cdr.LayoutError, match="length of sequence 'transforms'"):
        cdr.layout(store, 'tf2_msgs/msg/TFMessage')
    with pytest.raises(cdr.LayoutError, match="string 'header.frame_id'"):
        cdr.layout(store, 'sensor_msgs/msg/JointState', lengths={'name': 0})
    with pytest.raises(cdr.LayoutError, match='not little-endian'):
        cdr.layout(store, 'sensor_msgs/msg/JointState', b'\x01\x00\x00\x00' + bytes(40))
    with pytest.raises(cdr.LayoutError, match='walked'):
        cdr.layout(store, 'sensor_msgs/msg/JointState', _joint_state(store, 1)[1][:-9])


def test_the_wire_modules_import_without_rclpy():
    code = ('import sys; import vsd_ros.cdr, vsd_ros.msgdefs, vsd_ros.wire; '
            "assert not [m for m in sys.modules if m.startswith('rclpy')], 'rclpy imported'")
    r = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=scaled(60))
    assert r.returncode == 0, r.stderr
