"""Quaternions and frames across every message boundary, with orientations whose x, y, z and w
all differ (the paper's poses have x = y and z = w, so a swap of either pair cannot show).

goal_pose -> goal node -> setpoint (base_link and a rotated, translated world frame),
setpoint -> controller -> controller/state (and runtime gains -> the law the controller uses),
the sim's reset by pose, and the whole chain closed through the physics. Expected values come
from hand computation, MuJoCo's own quaternion functions (`mju_*`) and the numpy DH oracle,
never from vsd's quaternion code.
"""
import math
import os

import mujoco
import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from vsd_msgs.msg import ControllerState, EffortCommand
from vsd_msgs.srv import ResetSim

from vsd_core import arm, dh
from harness import scaled

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PRODUCTION = os.path.join(REPO, 'config', 'vsd.yaml')
DESC = arm.load_description()
SETPOINT_QOS = QoSProfile(depth=2, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
DEEP = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


# ---- MuJoCo's quaternion functions, [w, x, y, z] ------------------------------------------------
def axis_angle(axis, deg):
    q = np.zeros(4)
    mujoco.mju_axisAngle2Quat(q, np.asarray(axis, float) / np.linalg.norm(axis), math.radians(deg))
    return q


def mul(a, b):
    q = np.zeros(4)
    mujoco.mju_mulQuat(q, np.asarray(a, float), np.asarray(b, float))
    return q


def rotate(q, v):
    out = np.zeros(3)
    mujoco.mju_rotVecQuat(out, np.asarray(v, float), np.asarray(q, float))
    return out


def matrix(q):
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(q, float))
    return R.reshape(3, 3)


def quat_of(R):
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(R, float).reshape(9))
    return q


def same_rotation(a, b, atol=1e-12):
    """Quaternions a and b ([w, x, y, z] or (x, y, z, w), both alike) equal up to sign."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.allclose(a, b, rtol=0.0, atol=atol) or np.allclose(a, -b, rtol=0.0, atol=atol)


# The Fig. 2 target ZXY (90, 25, 0) = Rz(90) Rx(25) (x = y, z = w), turned 25 deg about
# (2, -1, 1): reachable, and w, x, y, z all different (0.5995, 0.3459, 0.1969, 0.6944).
FIG2_TARGET = mul(axis_angle([0, 0, 1], 90.0), axis_angle([1, 0, 0], 25.0))
ASYM = mul(FIG2_TARGET, axis_angle([2, -1, 1], 25.0))
ASYM_XYZW = (ASYM[1], ASYM[2], ASYM[3], ASYM[0])
X_GOAL = np.array([0.35, -0.31, 0.3])


def test_the_test_orientation_is_asymmetric():
    w, x, y, z = ASYM
    assert min(abs(a - b) for a, b in [(w, x), (w, y), (w, z), (x, y), (x, z), (y, z)]) > 0.05
    assert np.allclose(FIG2_TARGET[1], FIG2_TARGET[2]) and np.allclose(FIG2_TARGET[0], FIG2_TARGET[3])


def pose(x, xyzw, frame='base_link', stamp_ns=0):
    m = PoseStamped()
    m.header.frame_id = frame
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in x)
    o = m.pose.orientation
    o.x, o.y, o.z, o.w = (float(v) for v in xyzw)
    return m


def xyzw_of(msg_quaternion):
    o = msg_quaternion
    return np.array([o.x, o.y, o.z, o.w])


def position_of(msg_point):
    return np.array([msg_point.x, msg_point.y, msg_point.z])


# ---- goal_pose -> setpoint -------------------------------------------------------------------
@pytest.fixture
def goal_io(context, executor, spin, collector):
    """`make(world_to_base) -> send(msg) -> the setpoint it produced` on a fresh goal node."""
    from vsd_controller.goal_node import GoalNode
    made = []

    def make(world_to_base=(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)):
        node = GoalNode(context=context, parameter_overrides=[
            Parameter('world_to_base', value=[float(v) for v in world_to_base])])
        made.append(node)
        executor.add_node(node)
        col = collector({'setpoint': PoseStamped})
        pub = col.node.create_publisher(PoseStamped, 'goal_pose', 10)
        assert spin(executor, lambda: pub.get_subscription_count() > 0, 10.0)

        def send(msg):
            n = len(col.msgs['setpoint'])
            pub.publish(msg)
            assert spin(executor, lambda: len(col.msgs['setpoint']) > n, 10.0), 'no set-point'
            sp = col.msgs['setpoint'][-1]
            assert sp.header.frame_id == 'base_link'
            return sp
        return node, send

    yield make
    for node in made:
        node.destroy_node()


def test_goal_orientation_reaches_the_setpoint_component_by_component(goal_io):
    _, send = goal_io()
    sp = send(pose(X_GOAL, ASYM_XYZW))
    np.testing.assert_allclose(xyzw_of(sp.pose.orientation), ASYM_XYZW, rtol=0.0, atol=1e-15)
    np.testing.assert_array_equal(position_of(sp.pose.position), X_GOAL)
    sp = send(pose(X_GOAL, [3.0 * c for c in ASYM_XYZW]))           # normalised, same rotation
    assert same_rotation(xyzw_of(sp.pose.orientation), ASYM_XYZW, atol=1e-15)


def test_world_goal_rotated_90_deg_about_z_and_moved_by_hand(goal_io):
    """base_link in the world: at t = (0.1, -0.2, 0.05) m, turned +90 deg about z, so
    x_base = R^T (x_world - t) with R^T (dx, dy, dz) = (dy, -dx, dz) (worked by hand):
    x_world = (0.4, 0.1, 0.3) gives d = (0.3, 0.3, 0.25) and x_base = (0.3, -0.3, 0.25)."""
    s = math.sqrt(0.5)
    _, send = goal_io((0.1, -0.2, 0.05, 0.0, 0.0, s, s))
    q_wb = np.array([s, 0.0, 0.0, s])
    q_world = mul(q_wb, ASYM)                    # the goal's orientation as seen in the world
    sp = send(pose((0.4, 0.1, 0.3), (q_world[1], q_world[2], q_world[3], q_world[0]), frame='world'))
    np.testing.assert_allclose(position_of(sp.pose.position), (0.3, -0.3, 0.25), rtol=0.0, atol=1e-12)
    assert same_rotation(xyzw_of(sp.pose.orientation), ASYM_XYZW)


def test_world_goal_in_a_general_frame_set_at_runtime(goal_io):
    """A world_to_base with an asymmetric rotation, set by a parameter change: the set-point
    mapped back into the world by MuJoCo (x_w = t + R x_b, xi_w = xi_wb xi_b) is the goal."""
    node, send = goal_io()
    q_wb = mul(axis_angle([1.0, -2.0, 0.5], 70.0), axis_angle([0, 0, 1], 30.0))
    t = np.array([0.2, 0.1, -0.15])
    [result] = node.set_parameters([Parameter('world_to_base', value=[
        *t.tolist(), float(q_wb[1]), float(q_wb[2]), float(q_wb[3]), float(q_wb[0])])])
    assert result.successful, result.reason
    x_base = np.array([0.3, -0.3, 0.25])
    x_world = t + rotate(q_wb, x_base)
    q_world = mul(q_wb, ASYM)
    sp = send(pose(x_world, (q_world[1], q_world[2], q_world[3], q_world[0]), frame='world'))
    np.testing.assert_allclose(t + rotate(q_wb, position_of(sp.pose.position)), x_world, atol=1e-12)
    o = sp.pose.orientation
    assert same_rotation(mul(q_wb, [o.w, o.x, o.y, o.z]), q_world)
    assert same_rotation(xyzw_of(o), ASYM_XYZW)


# ---- setpoint -> controller -> controller/state; runtime gains -> the law in use ------------------
def _vee_sym(M):
    return 0.5 * np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])


Q_STATE = np.array(DESC.home) + np.array([0.1, -0.2, 0.15, 0.3, -0.1, 0.2, -0.25])
QDOT_STATE = np.array([0.3, -0.2, 0.1, 0.4, -0.3, 0.2, -0.1])
X_D = np.array([0.3, -0.3, 0.25])


@pytest.fixture
def controller(context, executor, spin, collector):
    """A controller node fed the set-point (X_D, ASYM) and joint states (Q_STATE, QDOT_STATE);
    `answer()` publishes the next state (1 ms on) and returns its controller/state."""
    from vsd_controller.controller_node import ControllerNode
    ctl = ControllerNode(context=context)
    executor.add_node(ctl)
    col = collector({'controller/state': ControllerState, 'effort_command': EffortCommand})
    sp_pub = col.node.create_publisher(PoseStamped, 'setpoint', SETPOINT_QOS)
    js_pub = col.node.create_publisher(JointState, 'joint_states', DEEP)
    assert spin(executor, lambda: sp_pub.get_subscription_count() > 0
                and js_pub.get_subscription_count() > 0, 10.0)
    sp_pub.publish(pose(X_D, ASYM_XYZW))
    states, commands = col.msgs['controller/state'], col.msgs['effort_command']
    js = JointState(name=list(arm.JOINT_NAMES), position=Q_STATE.tolist(),
                    velocity=QDOT_STATE.tolist(), effort=[0.0] * 7)

    class Rig:
        node = ctl

        def setpoint(self, msg):
            sp_pub.publish(msg)

        @property
        def stamp_ns(self):
            """Stamp of the last state published, ns."""
            return js.header.stamp.nanosec

        def answer(self):
            n = len(states)
            js.header.stamp.nanosec += 1_000_000
            js_pub.publish(js)
            assert spin(executor, lambda: len(states) > n and len(commands) > n, 10.0), 'no answer'
            s, c = states[-1], commands[-1]
            assert (s.header.stamp.nanosec, c.header.stamp.nanosec) == (js.header.stamp.nanosec,) * 2
            return s, np.array(c.effort)

    rig = Rig()
    # Until the set-point arrives the controller holds its first pose: answer states until one
    # is answered with the set-point active.
    assert any(rig.answer()[0].setpoint_active for _ in range(200)), 'the set-point never came'
    yield rig
    ctl.destroy_node()


def test_controller_reads_the_setpoint_and_publishes_its_errors(controller):
    """A set-point with an asymmetric quaternion and a joint state go into the controller; its
    controller/state carries the set-point unchanged, the pose of the DH oracle and
    e_o = R_d vee(skew(R_d^T R)) with R_d = mju_quat2Mat of the numbers sent."""
    s, _ = controller.answer()
    np.testing.assert_allclose(xyzw_of(s.setpoint.orientation), ASYM_XYZW, rtol=0.0, atol=1e-15)
    np.testing.assert_array_equal(position_of(s.setpoint.position), X_D)
    x, R = dh.forward(DESC.dh, Q_STATE)
    np.testing.assert_allclose(position_of(s.pose.position), x, atol=1e-12)
    w_xyz = quat_of(R)
    assert same_rotation(xyzw_of(s.pose.orientation), (*w_xyz[1:], w_xyz[0]), atol=1e-9)
    np.testing.assert_allclose(position_of(s.e_p), x - X_D, atol=1e-12)
    R_d = matrix(ASYM)
    e_o = R_d @ _vee_sym(R_d.T @ R)                      # sin(theta~) u~, base frame
    np.testing.assert_allclose(position_of(s.e_o), e_o, atol=1e-9)
    theta = math.acos(max(-1.0, min(1.0, (np.trace(R_d.T @ R) - 1.0) / 2.0)))
    assert s.orientation_error_angle == pytest.approx(theta, abs=1e-7)
    assert np.linalg.norm(e_o) > 0.1, 'a real orientation error, or this shows nothing'


def test_a_timed_setpoint_takes_effect_at_the_state_of_its_stamp(controller, spin, executor):
    """A set-point stamped 3 ms ahead is used from the state stamped with that time on, not one
    state earlier or later (deterministic switches, README)."""
    t_switch = controller.stamp_ns + 3_000_000
    x_new = X_D + np.array([0.01, 0.0, -0.01])
    controller.setpoint(pose(x_new, ASYM_XYZW, stamp_ns=t_switch))
    spin(executor, lambda: False, 0.2)                  # delivered before the next states
    used = {}
    for _ in range(5):
        s, _ = controller.answer()
        used[s.header.stamp.nanosec] = position_of(s.setpoint.position)
    for stamp, x in used.items():
        np.testing.assert_array_equal(x, x_new if stamp >= t_switch else X_D, err_msg=str(stamp))
    assert min(used) < t_switch <= max(used)


def test_runtime_gains_are_the_ones_the_law_uses(controller):
    """Every gain and option changed at runtime (ros2 param set's path): the next answer's torque
    terms are Eq. (22) with the new values, built from the DH oracle; the effort_command is
    their sum, clipped at the new effort_limits."""
    k_posture, c0 = 3.0, [0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]
    new = dict(kp=250.0, cp=25.0, ko=15.0, co=2.5, c0=c0, posture_gain=k_posture,
               gravity_compensation=False)
    results = controller.node.set_parameters([Parameter(k, value=v) for k, v in new.items()])
    assert all(r.successful for r in results), [r.reason for r in results]
    s, effort = controller.answer()
    x, R = dh.forward(DESC.dh, Q_STATE)
    J = dh.jacobian(DESC.dh, Q_STATE)
    Jp, Jo = J[:3], J[3:]
    R_d = matrix(ASYM)
    e_p, e_o = x - X_D, R_d @ _vee_sym(R_d.T @ R)
    _, _, Vt = np.linalg.svd(J)
    n = Vt[-1]                                           # null space of J
    expected = {
        'tau_position': -Jp.T @ (25.0 * Jp @ QDOT_STATE + 250.0 * e_p),
        'tau_orientation': -Jo.T @ (2.5 * Jo @ QDOT_STATE + 15.0 * e_o),
        'tau_damping': -np.array(c0) * QDOT_STATE,
        'tau_gravity': np.zeros(7),
        'tau_posture': -k_posture * n * (n @ (Q_STATE - DESC.home)),
    }
    for name, value in expected.items():
        np.testing.assert_allclose(getattr(s, name), value, atol=1e-8, err_msg=name)
    total = sum(expected.values())
    assert not s.saturated and np.max(np.abs(total)) < 20.0
    np.testing.assert_allclose(effort, total, atol=1e-8)
    assert s.position_potential == pytest.approx(0.5 * 250.0 * e_p @ e_p, rel=1e-9)

    limits = [0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5]
    [r] = controller.node.set_parameters([Parameter('effort_limits', value=limits)])
    assert r.successful, r.reason
    s, effort = controller.answer()
    assert s.saturated and np.any(np.abs(total) > limits)
    np.testing.assert_allclose(effort, np.clip(total, -np.array(limits), limits), atol=1e-8)


# ---- the sim's reset by pose ----------------------------------------------------------------
def test_sim_reset_by_pose_puts_the_end_effector_at_that_pose(context, executor, spin):
    import rclpy
    from vsd_sim.sim_node import SimNode
    sim = SimNode(context=context)
    client_node = rclpy.create_node('reset_client', context=context)
    try:
        for n in (sim, client_node):
            executor.add_node(n)
        client = client_node.create_client(ResetSim, 'sim/reset')
        assert spin(executor, client.service_is_ready, 10.0)
        request = ResetSim.Request(target=ResetSim.Request.TARGET_POSE)
        request.pose = pose(X_GOAL, ASYM_XYZW).pose
        future = client.call_async(request)
        assert spin(executor, future.done, 30.0)
        res = future.result()
    finally:
        client_node.destroy_node()
        sim.destroy_node()
    assert res.success, res.message
    x, R = dh.forward(DESC.dh, np.array(res.joint_positions))
    np.testing.assert_allclose(x, X_GOAL, atol=1e-9)
    np.testing.assert_allclose(R, matrix(ASYM), atol=1e-9)


# ---- the whole chain through the physics ------------------------------------------------------
def test_the_arm_reaches_an_asymmetric_goal_sent_on_goal_pose(context):
    """goal_pose -> goal -> setpoint -> controller -> effort_command -> sim: the arm ends at the
    pose that was sent, judged from joint_states by the DH oracle (not by the controller's own
    errors, which are measured against the set-point it read)."""
    import rclpy
    from vsd_bringup.system import System
    start = [Parameter('initial_state', value='pose'),
             Parameter('initial_position', value=[0.25, -0.31, 0.1]),
             Parameter('initial_orientation_zxy_deg', value=[90.0, -30.0, 0.0])]
    system = System(param_files=[PRODUCTION], overrides={'sim': start}, context=context)
    try:
        node = rclpy.create_node('operator', context=context)
        pub = node.create_publisher(PoseStamped, 'goal_pose', 10)
        states, setpoints = [], []
        node.create_subscription(JointState, 'joint_states', lambda m: states.append(m.position), DEEP)
        node.create_subscription(PoseStamped, 'setpoint', setpoints.append, SETPOINT_QOS)
        system.add_node(node)
        assert system.spin_until(lambda: pub.get_subscription_count() > 0 and states, scaled(10.0))
        pub.publish(pose(X_GOAL, ASYM_XYZW))
        assert system.spin_until(lambda: setpoints, scaled(10.0))
        system.run_until(system.sim_time + 3.0, timeout=scaled(120.0))
        states.clear()
        assert system.spin_until(lambda: len(states) > 10, scaled(10.0))
        q = np.array(states[-1])
    finally:
        system.close()
    x, R = dh.forward(DESC.dh, q)
    angle = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(matrix(ASYM).T @ R) - 1.0) / 2.0))))
    assert np.linalg.norm(x - X_GOAL) < 1e-3 and angle < 0.1, (np.linalg.norm(x - X_GOAL), angle)
