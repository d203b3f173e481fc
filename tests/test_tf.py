"""TF, robot description and the paper's arm as URDF (issues 14 and 12.3).

- The URDF generated from config/arm.yaml is the committed and installed one, and loaded back
  (a numpy chain and MuJoCo's own URDF compiler) its FK, Jacobian, masses and g(q) equal the DH
  model's.
- The sim's /tf, /tf_static and robot_description, and the goal node's `setpoint` frame, over
  DDS: every link's transform equals FK of the description received, to 1e-9.
- The recorder puts them in the bag with full definitions; rosbags and mcap_ros2 decode them.
- tf2_msgs: the fallback has the stock type hash and no stock colcon build sees it.
"""
import json
import os
import subprocess
from pathlib import Path

import mujoco
import numpy as np
import pytest
import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from vsd_core import arm, dh, quaternion, urdf
from vsd_core.frames import ArmFrames
from harness import scaled

REPO = Path(__file__).resolve().parents[1]
INSTALL = REPO / 'ros2_ws' / 'install'
COMMITTED_URDF = REPO / 'src' / 'vsd_core' / 'urdf' / 'vsd_arm.urdf'
FIG2 = [REPO / 'config' / 'vsd.yaml', REPO / 'config' / 'fig2.yaml']
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


@pytest.fixture(scope='module')
def desc():
    return arm.load_description(REPO / 'config' / 'arm.yaml')


@pytest.fixture(scope='module')
def text(desc):
    return urdf.to_urdf(desc)


def _random_q(n, seed=0):
    return np.random.default_rng(seed).uniform(-np.pi, np.pi, (n, arm.N_JOINTS))


def _T(t, xi):
    T = np.eye(4)
    T[:3, :3] = quaternion.to_matrix(xi)
    T[:3, 3] = t
    return T


def _compose(transforms, root='base_link'):
    """``{child: 4x4 in root}`` from ``[(parent, child, t, xi)]`` (any order)."""
    out, left = {root: np.eye(4)}, list(transforms)
    while left:
        ready = [tr for tr in left if tr[0] in out]
        assert ready, f'transforms not connected to {root}: {[tr[:2] for tr in left]}'
        for parent, child, t, xi in ready:
            out[child] = out[parent] @ _T(t, xi)
        left = [tr for tr in left if tr[1] not in out]
    return out


# ---- the URDF ------------------------------------------------------------------------------
def test_committed_and_installed_urdf_are_current(text):
    """The committed file is what config/arm.yaml generates (regenerate: see the message)."""
    hint = ('regenerate: scripts/with-env.sh vsd-run-inner vsd_core arm_urdf '
            '--arm-description config/arm.yaml -o src/vsd_core/urdf/vsd_arm.urdf')
    assert COMMITTED_URDF.read_text() == text, hint
    installed = INSTALL / 'vsd_core' / 'share' / 'vsd_core' / 'urdf' / 'vsd_arm.urdf'
    assert installed.read_text() == text, 'the install is stale: run make setup'
    assert urdf.installed_urdf_path() == installed


def test_arm_urdf_cli_checks_and_writes(tmp_path):
    exe = INSTALL / 'vsd_core' / 'lib' / 'vsd_core' / 'arm_urdf'
    out = tmp_path / 'arm.urdf'
    assert subprocess.run([exe, '--arm-description', REPO / 'config' / 'arm.yaml', '-o', out],
                          timeout=scaled(60)).returncode == 0
    ok = subprocess.run([exe, '--check', COMMITTED_URDF], capture_output=True, text=True, timeout=scaled(60))
    assert ok.returncode == 0 and 'current' in ok.stderr
    edited = out.read_text().replace('effort="150.0"', 'effort="151.0"', 1)
    assert edited != out.read_text()
    out.write_text(edited)
    stale = subprocess.run([exe, '--check', out], capture_output=True, text=True, timeout=scaled(60))
    assert stale.returncode == 1 and 'NOT current' in stale.stderr
    bad = subprocess.run([exe, '--arm-description', tmp_path / 'missing.yaml'], capture_output=True,
                         text=True, timeout=scaled(60))
    assert bad.returncode == 2 and 'missing.yaml' in bad.stderr


def test_urdf_chain_fk_and_jacobian_equal_dh(text, desc):
    chain = urdf.Chain(text)
    assert chain.joint_names == list(arm.JOINT_NAMES)
    assert chain.link_names == [*arm.LINK_NAMES, arm.EE_LINK]
    np.testing.assert_allclose(chain.lower, desc.joint_range[:, 0], atol=1e-15)
    np.testing.assert_allclose(chain.upper, desc.joint_range[:, 1], atol=1e-15)
    np.testing.assert_array_equal(chain.effort, desc.effort_limit)
    for q in _random_q(50):
        x, R = chain.forward(q)
        x_dh, R_dh = dh.forward(desc.dh, q)
        np.testing.assert_allclose(x, x_dh, atol=1e-12)
        np.testing.assert_allclose(R, R_dh, atol=1e-12)
        np.testing.assert_allclose(chain.jacobian(q), dh.jacobian(desc.dh, q), atol=1e-12)
        # Each link's origin is on its joint axis: DH frame i-1, whose z is the axis.
        frames, F = chain.frames(q), dh.frames(desc.dh, q)
        for i, link in enumerate(arm.LINK_NAMES):
            np.testing.assert_allclose(frames[link][:3, 3], F[i][:3, 3], atol=1e-12)
            np.testing.assert_allclose(frames[link][:3, 2], F[i][:3, 2], atol=1e-12)


def test_urdf_loaded_by_mujoco_equals_the_dh_model(text, desc):
    """MuJoCo's URDF compiler on the file: ee_link pose and Jacobian = DH; inertia and g(q) =
    the sim's model (armature set after loading: URDF cannot hold it)."""
    spec = mujoco.MjSpec.from_string(text)
    spec.compiler.fusestatic = False        # keep ee_link as a body
    m = spec.compile()
    m.dof_armature[:] = desc.armature
    ours = arm.build_model(desc)
    assert [m.joint(j).name for j in range(m.njnt)] == list(arm.JOINT_NAMES)
    ee = m.body(arm.EE_LINK).id
    d, d_ours = mujoco.MjData(m), mujoco.MjData(ours)
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    for q in _random_q(20, seed=1):
        d.qpos[:] = q
        mujoco.mj_forward(m, d)
        x, R = dh.forward(desc.dh, q)
        np.testing.assert_allclose(d.xpos[ee], x, atol=1e-12)
        np.testing.assert_allclose(d.xmat[ee].reshape(3, 3), R, atol=1e-12)
        mujoco.mj_jacBody(m, d, jp, jr, ee)
        np.testing.assert_allclose(np.vstack((jp, jr)), dh.jacobian(desc.dh, q), atol=1e-12)
        d_ours.qpos[:] = q
        mujoco.mj_forward(ours, d_ours)
        g, g_ours = np.zeros(m.nv), np.zeros(m.nv)
        d.qvel[:] = d_ours.qvel[:] = 0.0
        mujoco.mj_rne(m, d, 0, g)
        mujoco.mj_rne(ours, d_ours, 0, g_ours)
        np.testing.assert_allclose(g, g_ours, atol=1e-12)
        H, H_ours = np.zeros((m.nv, m.nv)), np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, H)
        mujoco.mj_fullM(ours, d_ours, H_ours)
        np.testing.assert_allclose(H, H_ours, atol=1e-12)
    for link in arm.LINK_NAMES:
        np.testing.assert_allclose(m.body(link).mass, ours.body(link).mass, rtol=1e-15)
        np.testing.assert_allclose(m.body(link).ipos, ours.body(link).ipos, atol=1e-15)
        # (MuJoCo's URDF compiler may order the principal axes differently: compare tensors)
        tensor = [quaternion.to_matrix(b.iquat) @ np.diag(b.inertia) @ quaternion.to_matrix(b.iquat).T
                  for b in (m.body(link), ours.body(link))]
        np.testing.assert_allclose(tensor[0], tensor[1], atol=1e-15)
    np.testing.assert_allclose(m.jnt_range, ours.jnt_range, atol=1e-15)


def test_rpy_round_trip_including_gimbal_lock():
    rng = np.random.default_rng(3)
    cases = [quaternion.to_matrix(quaternion.normalize(rng.normal(size=4))) for _ in range(200)]
    for pitch in (np.pi / 2, -np.pi / 2):
        for yaw_minus_roll in (0.0, 0.3, -2.0):
            cases.append(urdf.rpy_to_matrix((0.7, pitch, 0.7 + yaw_minus_roll)))
    for R in cases:
        np.testing.assert_allclose(urdf.rpy_to_matrix(urdf.matrix_to_rpy(R)), R, atol=1e-12)


def test_world_to_base_goes_into_the_urdf_and_the_frames(desc):
    pose = (0.1, -0.2, 0.3, *quaternion.to_xyzw(quaternion.from_axis_angle((0, 0, 1), 0.5)))
    chain = urdf.Chain(urdf.to_urdf(desc, world_to_base=pose), base=urdf.WORLD_FRAME)
    q = _random_q(1, seed=4)[0]
    T = chain.frames(q)[arm.EE_LINK]
    t, R = urdf.pose_from_xyzw(pose)
    x, R_dh = dh.forward(desc.dh, q)
    np.testing.assert_allclose(T[:3, 3], t + R @ x, atol=1e-12)
    np.testing.assert_allclose(T[:3, :3], R @ R_dh, atol=1e-12)
    frames = ArmFrames(arm.build_model(desc), pose)
    composed = _compose(frames.transforms(q), root=urdf.WORLD_FRAME)
    np.testing.assert_allclose(composed[arm.EE_LINK], T, atol=1e-12)


def test_chain_errors_are_clear(text):
    with pytest.raises(ValueError, match='not well-formed XML'):
        urdf.Chain('<robot name="x"><link name="a"></robot>')
    with pytest.raises(ValueError, match="no link 'tool0'"):
        urdf.Chain(text, tip='tool0')
    with pytest.raises(ValueError, match="no chain from 'link3' to 'link1'"):
        urdf.Chain(text, base='link3', tip='link1')


# ---- the TF tree (ROS-free) ----------------------------------------------------------------
def test_arm_frames_equal_urdf_fk_and_mujoco_for_every_link(text, desc):
    model = arm.build_model(desc)
    data = mujoco.MjData(model)
    frames = ArmFrames(model)
    chain = urdf.Chain(text, base=urdf.WORLD_FRAME)
    assert [c for _, c, *_ in frames.transforms(np.zeros(7))] == \
        ['base_link', arm.EE_LINK, *arm.LINK_NAMES]
    for q in _random_q(50, seed=2):
        composed = _compose(frames.transforms(q), root=urdf.WORLD_FRAME)
        expected = chain.frames(q)
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        for link in ['base_link', *arm.LINK_NAMES, arm.EE_LINK]:
            np.testing.assert_allclose(composed[link], expected[link], atol=1e-12, err_msg=link)
        for link in arm.LINK_NAMES:
            np.testing.assert_allclose(composed[link][:3, 3], data.xpos[model.body(link).id], atol=1e-12)
            np.testing.assert_allclose(composed[link][:3, :3], data.xmat[model.body(link).id].reshape(3, 3),
                                       atol=1e-12)


def test_tf_message_bytes_equal_rclpy():
    from geometry_msgs.msg import TransformStamped
    from rclpy.serialization import deserialize_message, serialize_message
    from tf2_msgs.msg import TFMessage
    from vsd_ros import wire
    pairs = [('base_link', 'link1'), ('link1', 'link_two')]
    t = [(0.1, 0.2, 0.3), (-1.0, 2.5, 1e-9)]
    r = [(0.0, 0.0, 0.0, 1.0), (0.5, -0.5, 0.5, 0.5)]
    ns = 12_345_678_901
    msg = TFMessage()
    for (p, c), ti, ri in zip(pairs, t, r):
        m = TransformStamped()
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(ns, 10**9)
        m.header.frame_id, m.child_frame_id = p, c
        m.transform.translation.x, m.transform.translation.y, m.transform.translation.z = ti
        m.transform.rotation.x, m.transform.rotation.y, m.transform.rotation.z, m.transform.rotation.w = ri
        msg.transforms.append(m)
    ours = wire.TFMessageEncoder(pairs).encode(ns, t, r)
    # Equal as messages and in length (rclpy leaves its alignment padding uninitialised).
    assert deserialize_message(ours, TFMessage) == msg
    assert len(ours) == len(serialize_message(msg))


# ---- tf2_msgs -----------------------------------------------------------------------------
def test_tf2_msgs_has_the_stock_type_hash_and_the_fallback_never_shadows(tmp_path):
    from rosbags.typesys import Stores, get_typestore
    from ament_index_python.packages import get_package_share_directory
    stock = get_typestore(Stores.ROS2_JAZZY).hash_rihs01('tf2_msgs/msg/TFMessage')
    share = Path(get_package_share_directory('tf2_msgs'))
    hashes = json.loads((share / 'msg' / 'TFMessage.json').read_text())['type_hashes']
    assert hashes[0] == {'type_name': 'tf2_msgs/msg/TFMessage', 'hash_string': stock}
    assert (REPO / 'fallback' / 'tf2_msgs' / 'msg' / 'TFMessage.msg').read_text() == \
        'geometry_msgs/TransformStamped[] transforms\n'
    venv_has_it = (Path(os.environ.get('VIRTUAL_ENV', REPO / '.venv')) / 'share' / 'ament_index' /
                   'resource_index' / 'packages' / 'tf2_msgs').is_file()
    assert (INSTALL / 'tf2_msgs').is_dir() != venv_has_it   # built here exactly when missing
    # A stock colcon build of the repository (e.g. the clone in a workspace's src/) skips it.
    listed = subprocess.run(['colcon', '--log-base', str(tmp_path), 'list', '--names-only',
                             '--base-paths', str(REPO)],
                            capture_output=True, text=True, timeout=scaled(120), cwd=REPO)
    assert listed.returncode == 0, listed.stderr
    names = listed.stdout.split()
    assert 'vsd_core' in names and 'tf2_msgs' not in names


# ---- over DDS: the sim, the goal node and the recorder --------------------------------------
@pytest.fixture(scope='module')
def live(tmp_path_factory):
    """Fig. 2 for 0.6 s of sim time through the nodes with the recorder and a collector."""
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    from tf2_msgs.msg import TFMessage
    from vsd_bag.record import Recorder
    from vsd_bringup.system import System
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    bag = tmp_path_factory.mktemp('tf') / 'run'
    got = {'/tf': [], '/tf_static': [], '/robot_description': [], 'joint_states': [], 'setpoint': []}
    system = None
    try:
        recorder = Recorder(output=bag, context=ctx, discovery_period=0.1)
        system = System(param_files=FIG2, context=ctx, extra_nodes=[recorder],
                        overrides={'sim': [rclpy.parameter.Parameter('start_paused', value=True)]})
        node = rclpy.create_node('tf_collector', context=ctx)
        data = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        for topic, kind, qos in (('/tf', TFMessage, data), ('/tf_static', TFMessage, LATCHED),
                                 ('/robot_description', String, LATCHED),
                                 ('joint_states', JointState, data), ('setpoint', PoseStamped, LATCHED)):
            node.create_subscription(kind, topic, got[topic].append, qos)
        system.add_node(node)
        wanted = ('/tf', '/tf_static', '/robot_description', '/joint_states')
        assert system.spin_until(lambda: (recorder.discover() or True)
                                 and all(t in recorder.bag.topics for t in wanted), 30.0), recorder.bag.topics
        system.spin_until(lambda: False, scaled(0.3))
        # Before the subscriptions matched, the paused sim's first state made one /tf each.
        before = dict(sim_tf=system.sim.tf.published, goal_tf=system.goal._tf.published)
        got['/tf'].clear()
        system.sim.set_paused(False)
        system.run_until(0.6, timeout=scaled(120.0))
        system.sim.set_paused(True)
        counts = dict(sim_tf=system.sim.tf.published - before['sim_tf'],
                      goal_tf=system.goal._tf.published - before['goal_tf'])
        sent = sum(counts.values())
        assert system.spin_until(lambda: len(got['/tf']) >= sent and recorder.counts.get('/tf', 0) >= sent, scaled(10.0))
        recorder.close()
    finally:
        if system is not None:
            system.close()
        rclpy.try_shutdown(context=ctx)
    return got, bag, counts


def _transforms(msg):
    out = []
    for tr in msg.transforms:
        t, r = tr.transform.translation, tr.transform.rotation
        stamp = tr.header.stamp.sec * 10**9 + tr.header.stamp.nanosec
        out.append((tr.header.frame_id, tr.child_frame_id, np.array([t.x, t.y, t.z]),
                    quaternion.from_xyzw((r.x, r.y, r.z, r.w)), stamp))
    return out


def test_sim_tf_equals_fk_of_the_description_for_every_link(live):
    """Each /tf of the sim at sim time t, with /tf_static, composes to the FK of the received
    robot_description at the joint_states of time t, for every link, to 1e-9."""
    got, _, counts = live
    assert len(got['/robot_description']) == 1 and len(got['/tf_static']) == 1
    description = got['/robot_description'][0].data
    assert description == COMMITTED_URDF.read_text()    # default world_to_base: the installed file
    chain = urdf.Chain(description, base=urdf.WORLD_FRAME)
    static = [tr[:4] for tr in _transforms(got['/tf_static'][0])]
    assert sorted((p, c) for p, c, *_ in static) == [('link7', arm.EE_LINK), (urdf.WORLD_FRAME, 'base_link')]
    states = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec: np.array(m.position)
              for m in got['joint_states']}
    sim_tf = [m for m in got['/tf'] if m.transforms[0].child_frame_id != 'setpoint']
    assert len(sim_tf) == counts['sim_tf'] >= 25      # 0.6 s at tf_period 0.02 s
    stamps = []
    for msg in sim_tf:
        moving = _transforms(msg)
        assert [c for _, c, *_ in moving] == list(arm.LINK_NAMES)
        stamp = moving[0][4]
        assert all(tr[4] == stamp for tr in moving)
        stamps.append(stamp)
        composed = _compose(static + [tr[:4] for tr in moving], root=urdf.WORLD_FRAME)
        expected = chain.frames(states[stamp])
        for link in ['base_link', *arm.LINK_NAMES, arm.EE_LINK]:
            np.testing.assert_allclose(composed[link], expected[link], atol=1e-9, err_msg=link)
    assert np.all(np.diff(stamps) == 20_000_000)           # tf_period of sim time, exactly
    # The arm moved during the run (the test sees motion, not a still pose).
    first, last = (_compose(static + [tr[:4] for tr in _transforms(m)], urdf.WORLD_FRAME)[arm.EE_LINK]
                   for m in (sim_tf[0], sim_tf[-1]))
    assert np.linalg.norm(first[:3, 3] - last[:3, 3]) > 0.05


def test_a_viewer_that_joins_a_waiting_sim_gets_the_start_states_tf_at_once(context, executor, spin):
    """The sim without a controller holds time at 0 and publishes its start state again every
    republish_period: its /tf goes with it (issue 26: the first /tf came one tf_period after
    the start, so a viewer joining then drew no arm while joint_states had it), stamped 0 and
    equal to the FK of that state."""
    from sensor_msgs.msg import JointState
    from tf2_msgs.msg import TFMessage
    from vsd_sim.sim_node import SimNode
    sim = SimNode(context=context, cli_args=['--ros-args', '--params-file', str(FIG2[0]),
                                             '--params-file', str(FIG2[1])])
    node = rclpy.create_node('tf_viewer', context=context)     # joins after the sim started
    got = {'/tf': [], 'joint_states': []}
    data = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(TFMessage, '/tf', got['/tf'].append, data)
    node.create_subscription(JointState, 'joint_states', got['joint_states'].append, data)
    executor.add_node(sim)
    executor.add_node(node)
    try:
        assert spin(executor, lambda: got['/tf'] and got['joint_states'], 15.0), \
            (len(got['/tf']), len(got['joint_states']))
        assert sim.physics.time == 0.0                    # no controller: time stood still
        moving = _transforms(got['/tf'][0])
        assert {tr[4] for tr in moving} == {0}
        static = [(urdf.WORLD_FRAME, 'base_link', np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])),
                  *[tr for tr in sim.tf.frames.fixed if tr[0] != urdf.WORLD_FRAME]]
        composed = _compose(static + [tr[:4] for tr in moving], root=urdf.WORLD_FRAME)
        q = np.array(got['joint_states'][0].position)
        chain = urdf.Chain(COMMITTED_URDF.read_text(), base=urdf.WORLD_FRAME)
        expected = chain.frames(q)
        for link in [*arm.LINK_NAMES, arm.EE_LINK]:
            np.testing.assert_allclose(composed[link], expected[link], atol=1e-9, err_msg=link)
    finally:
        sim.destroy_node()
        node.destroy_node()


def test_goal_node_publishes_the_setpoint_frame(live):
    got, _, counts = live
    frames = [m for m in got['/tf'] if m.transforms[0].child_frame_id == 'setpoint']
    assert len(frames) == counts['goal_tf'] >= 25
    sp = got['setpoint'][-1].pose
    for msg in frames:
        (parent, child, t, xi, _), = _transforms(msg)
        assert (parent, child) == ('base_link', 'setpoint')
        np.testing.assert_array_equal(t, [sp.position.x, sp.position.y, sp.position.z])
        np.testing.assert_allclose(xi, quaternion.from_xyzw((sp.orientation.x, sp.orientation.y,
                                                            sp.orientation.z, sp.orientation.w)), atol=1e-15)


def test_bag_holds_tf_and_description_readable_by_rosbags_and_mcap(live):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    from vsd_bag.reader import BagReader
    got, bag, counts = live
    with BagReader(bag) as r:
        assert r.topics['/tf'].type == 'tf2_msgs/msg/TFMessage'
        assert r.topics['/tf'].count == counts['sim_tf'] + counts['goal_tf']
        assert r.topics['/tf_static'].count == 1 and r.topics['/robot_description'].count == 1
        assert r.topics['/tf_static'].qos[0]['durability'] == 'transient_local'
        assert r.topics['/robot_description'].qos[0]['durability'] == 'transient_local'
        # Log time of /tf = the transforms' sim-time stamp.
        for log_time, msg in r.decoded('/tf'):
            stamp = msg.transforms[0].header.stamp
            assert log_time == stamp.sec * 10**9 + stamp.nanosec
    with AnyReader([bag], default_typestore=get_typestore(Stores.EMPTY)) as r:   # schemas from the bag only
        conns = {c.topic: c for c in r.connections}
        assert 'MSG: geometry_msgs/TransformStamped' in conns['/tf'].msgdef.data
        decoded = {t: [r.deserialize(raw, c.msgtype) for c, _, raw in r.messages([conns[t]])]
                   for t in ('/tf', '/tf_static', '/robot_description')}
    assert decoded['/robot_description'][0].data == got['/robot_description'][0].data
    assert len(decoded['/tf']) == len(got['/tf'])
    last = decoded['/tf'][-1].transforms[-1]
    with open(next(Path(bag).glob('*.mcap')), 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        tf = [(schema.name, msg) for schema, channel, _, msg in reader.iter_decoded_messages(topics=['/tf'])]
    assert tf[0][0] == 'tf2_msgs/msg/TFMessage' and len(tf) == len(got['/tf'])
    assert tf[-1][1].transforms[-1].child_frame_id == last.child_frame_id
    assert tf[-1][1].transforms[-1].transform.rotation.w == last.transform.rotation.w


def test_report_of_the_bag_draws_the_recorded_arm(live, tmp_path):
    """analyze's report of the bag has the strobe picture and the GIF, drawn from the bag's
    robot_description and joint_states: every drawn link origin = DH FK at that state."""
    from vsd_bag import analyze, arm_figures
    _, bag, _ = live
    run = analyze.Run(bag, label='live').analyze()
    _, _, figures = analyze.write_report([run], tmp_path)
    assert {'arm.png', 'arm.gif'} <= {f.name for f in figures}
    assert all((tmp_path / n).stat().st_size > 10_000 for n in ('arm.png', 'arm.gif'))
    assert '![Animation of the arm](arm.gif)' in (tmp_path / 'report.md').read_text()
    desc = arm.load_description()
    drawn = arm_figures.strobe([run], tmp_path / 'again.png')   # description from the bag
    for t, pts in zip(drawn[0][0]['t'], drawn[0][0]['arms']):
        q = run.js_position[int(np.searchsorted(run.js_t, t))]
        F = dh.frames(desc.dh, q)
        np.testing.assert_allclose(pts[1:-1], F[:7, :3, 3], atol=1e-12)
        np.testing.assert_allclose(pts[-1], F[7][:3, 3], atol=1e-12)
