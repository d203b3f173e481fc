"""The node set over real DDS topics: sim, controller and goal nodes, in one process and as
separate processes, driven by goals; runtime parameters and goal validation."""
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from vsd_msgs.msg import ControllerState, GoalStatus

from vsd_bringup.system import System
from vsd_core import euler, quaternion
from vsd_core.kinematics import ArmModel
from harness import scaled

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIG = os.path.join(REPO, 'config')
INSTALL = os.path.join(REPO, 'ros2_ws', 'install')
PRODUCTION = [os.path.join(CONFIG, 'vsd.yaml')]
FIG2 = PRODUCTION + [os.path.join(CONFIG, 'fig2.yaml')]
X_TARGET = np.array([0.35, -0.31, 0.3])
R_TARGET = euler.zxy_to_matrix(np.radians([90.0, 25.0, 0.0]))
SETPOINT_QOS = QoSProfile(depth=2, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)


def pose_error(x, R):
    """(|x - x_target| m, angle of R_target^T R deg)."""
    c = (np.trace(R_TARGET.T @ R) - 1.0) / 2.0
    return float(np.linalg.norm(x - X_TARGET)), math.degrees(math.acos(max(-1.0, min(1.0, c))))


class Collector:
    """A test-side node that keeps every message of the topics it is given."""

    def __init__(self, context, topics):
        self.node = rclpy.create_node('collector', context=context)
        self.msgs = {}
        for topic, msg_type in topics.items():
            self.msgs[topic] = []
            qos = SETPOINT_QOS if topic == 'setpoint' else QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
            self.node.create_subscription(msg_type, topic, self.msgs[topic].append, qos)


def run_fig2(context, t_end, overrides=None, timeout=120.0):
    """Fig. 2 scenario through the nodes in one process; return (system, collector)."""
    system = System(param_files=FIG2, context=context, overrides=overrides)
    col = Collector(context, {'joint_states': JointState, 'controller/state': ControllerState})
    system.add_node(col.node)
    system.run_until(t_end, timeout=scaled(timeout))
    return system, col


def test_fig2_converges_in_one_process_with_production_yaml(context):
    system, col = run_fig2(context, 5.0)
    # run_until ends right after the state at t_end (not at its next wall-clock check)
    steps = system.sim.stats['steps']
    assert (steps, round(system.sim_time, 9)) == (5000, 5.0)
    # Messages still in flight when the loop stopped are spun in, so none is missed below.
    system.spin_until(lambda: len(col.msgs['controller/state']) >= steps, scaled(5.0))
    system.close()
    states = col.msgs['controller/state']
    assert len(states) >= 5000
    last = states[-1]
    e_p = math.sqrt(last.e_p.x ** 2 + last.e_p.y ** 2 + last.e_p.z ** 2)
    assert e_p < 1e-3 and math.degrees(last.orientation_error_angle) < 0.1
    # The controller's own numbers agree with an independent look at joint_states.
    js = col.msgs['joint_states'][-1]
    x, R = ArmModel().forward(np.array(js.position))
    err_p, err_o = pose_error(x, R)
    assert err_p < 1e-3 and err_o < 0.1
    # Corrected Eq. (28): E never rises from one state to the next (relative 1e-9).
    E = np.array([s.energy for s in states])
    assert E[0] > 1.0, 'the move must start with stored energy, or the check proves nothing'
    assert np.max(np.diff(E)) <= 1e-9 * E[0]
    assert E[-1] < 1e-3 * E[0]
    # Published terms add up.
    s = states[len(states) // 3]
    assert s.energy == pytest.approx(s.kinetic_energy + s.position_potential + s.orientation_potential)


def test_lockstep_is_deterministic():
    """Two runs of the same scenario give bit-identical joint_states."""
    runs = []
    for _ in range(2):
        ctx = rclpy.Context()
        rclpy.init(context=ctx)
        try:
            system, col = run_fig2(ctx, 1.0)
            system.close()
        finally:
            rclpy.try_shutdown(context=ctx)
        runs.append([(m.header.stamp.sec, m.header.stamp.nanosec, tuple(m.position), tuple(m.velocity),
                      tuple(m.effort)) for m in col.msgs['joint_states']])
    n = min(len(runs[0]), len(runs[1]))
    assert n >= 1000
    assert runs[0][:n] == runs[1][:n]
    # Consecutive stamps 1 ms apart: no step skipped or repeated.
    ns = [s * 10**9 + n_ for s, n_, *_ in runs[0][:n]]
    assert set(np.diff(ns)) == {1_000_000}


def _start(pkg, exe, *args):
    path = os.path.join(INSTALL, pkg, 'lib', pkg, exe)
    return subprocess.Popen([path, *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, env=os.environ.copy())


def _stop(procs):
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    outputs = []
    for p in procs:
        try:
            out, _ = p.communicate(timeout=scaled(10))
        except subprocess.TimeoutExpired:
            p.kill()
            out, _ = p.communicate()
        outputs.append(out)
    return outputs


def test_multiprocess_send_goal_converges(context, executor, spin):
    """The three executables as processes on loopback; a goal from send_goal is reached."""
    ros = ['--ros-args', '--params-file', PRODUCTION[0]]
    start = ['-p', 'initial_state:=pose', '-p', 'initial_position:=[0.25, -0.31, 0.1]',
             '-p', 'initial_orientation_zxy_deg:=[90.0, -30.0, 0.0]']
    procs = [_start('vsd_sim', 'sim_node', *ros, *start),
             _start('vsd_controller', 'controller_node', *ros),
             _start('vsd_controller', 'goal_node', *ros)]
    try:
        col = Collector(context, {'joint_states': JointState})
        executor.add_node(col.node)
        assert spin(executor, lambda: len(col.msgs['joint_states']) > 10, 30.0), 'no joint_states'
        goal = subprocess.run([os.path.join(INSTALL, 'vsd_controller', 'lib', 'vsd_controller', 'send_goal'),
                               '0.35', '-0.31', '0.3', '--zxy', '90', '25', '0', '--wait', '--timeout', f'{scaled(120):g}'],
                              capture_output=True, text=True, timeout=scaled(150), env=os.environ.copy())
        assert goal.returncode == 0, goal.stdout + goal.stderr
        assert 'reached' in goal.stdout + goal.stderr
        # Drain what queued up during the move, then judge the newest state.
        spin(executor, lambda: False, 1.0)
        col.msgs['joint_states'].clear()
        assert spin(executor, lambda: len(col.msgs['joint_states']) > 100, 10.0)
        js = col.msgs['joint_states'][-1]
        err_p, err_o = pose_error(*ArmModel().forward(np.array(js.position)))
        assert err_p < 1e-3 and err_o < 0.1
        assert max(abs(v) for v in js.velocity) < 1e-2
    finally:
        outputs = _stop(procs)
    for p, out in zip(procs, outputs):
        assert p.returncode in (0, -signal.SIGINT), out
        assert 'Traceback' not in out, out


def _set(executor, spin, client, params):
    future = client.set_parameters(params)
    assert spin(executor, future.done, 10.0)
    return future.result().results


def test_runtime_parameters_take_effect_or_are_rejected(context):
    from rclpy.parameter_client import AsyncParameterClient
    system, col = run_fig2(context, 0.2)
    ctl = system.controller
    node = rclpy.create_node('param_test', context=context)
    system.add_node(node)
    client = AsyncParameterClient(node, 'controller')
    assert system.spin_until(lambda: client.services_are_ready(), scaled(10.0))
    spin = lambda ex, cond, t: system.spin_until(cond, t)  # noqa: E731

    [ok] = _set(system.executor, spin, client, [Parameter('kp', value=800.0)])
    assert ok.successful
    assert ctl.law.gains.kp == 800.0 and ctl.p['kp'] == 800.0
    col.msgs['controller/state'].clear()
    system.run_until(system.sim_time + 0.05)
    s = col.msgs['controller/state'][-1]
    e2 = s.e_p.x ** 2 + s.e_p.y ** 2 + s.e_p.z ** 2
    assert s.position_potential == pytest.approx(0.5 * 800.0 * e2)   # the new kp is in use

    for bad, word in [(Parameter('kp', value=-1.0), 'kp'), (Parameter('ko', value=float('nan')), 'ko'),
                      (Parameter('c0', value=[0.5] * 6), 'c0'),
                      (Parameter('c0', value=[0.5] * 6 + [float('inf')]), 'c0'),
                      (Parameter('orientation_error', value='rodrigues'), 'orientation_error')]:
        [res] = _set(system.executor, spin, client, [bad])
        assert not res.successful and word in res.reason, (bad.name, res.reason)
    assert ctl.law.gains.kp == 800.0 and ctl.p['kp'] == 800.0
    assert ctl.p['orientation_error'] == 'quaternion' and list(ctl.law.gains.C0) == [0.5]
    [ok] = _set(system.executor, spin, client, [Parameter('orientation_error', value='euler_zyx')])
    assert ok.successful and ctl.law.options.orientation_error == 'euler_zyx'
    system.close()


def _goal(x, q_xyzw, frame='base_link'):
    m = PoseStamped()
    m.header.frame_id = frame
    m.pose.position.x, m.pose.position.y, m.pose.position.z = x
    m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w = q_xyzw
    return m


GOOD_Q = tuple(quaternion.to_xyzw(euler.zxy_to_quaternion(np.radians([90.0, 25.0, 0.0]))))
NAN = float('nan')
INF = float('inf')
BAD_GOALS = {   # case: (goal, the reason it must be rejected for)
    'nan position': (_goal((NAN, -0.31, 0.3), GOOD_Q), 'position has NaN/Inf: [nan, -0.31, 0.3]'),
    'inf position': (_goal((0.35, INF, 0.3), GOOD_Q), 'position has NaN/Inf: [0.35, inf, 0.3]'),
    'nan orientation': (_goal((0.35, -0.31, 0.3), (NAN, 0.0, 0.0, 1.0)), 'orientation has NaN/Inf'),
    'inf orientation': (_goal((0.35, -0.31, 0.3), (0.0, 0.0, -INF, 1.0)), 'orientation has NaN/Inf'),
    'zero quaternion': (_goal((0.35, -0.31, 0.3), (0.0, 0.0, 0.0, 0.0)), 'orientation is the zero quaternion'),
    'unknown frame': (_goal((0.35, -0.31, 0.3), GOOD_Q, frame='map'), "unknown frame 'map'"),
    'empty frame': (_goal((0.35, -0.31, 0.3), GOOD_Q, frame=''), 'empty frame_id'),
    'out of reach': (_goal((1.5, -0.31, 0.3), GOOD_Q), 'position [1.5, -0.31, 0.3] m (base_link) is outside the reach'),
}


@pytest.fixture
def goal_rig(context, executor, spin):
    """A goal node (world 0.1 m below base_link) plus a test node that sends and listens."""
    from vsd_controller.goal_node import GoalNode
    goal = GoalNode(context=context, cli_args=['--ros-args', '--params-file', PRODUCTION[0]],
                    parameter_overrides=[Parameter('world_to_base', value=[0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 1.0])])
    col = Collector(context, {'setpoint': PoseStamped, 'goal/status': GoalStatus})
    pub = col.node.create_publisher(PoseStamped, 'goal_pose', 10)
    for n in (goal, col.node):
        executor.add_node(n)
    assert spin(executor, lambda: pub.get_subscription_count() > 0, 10.0)

    def send(msg, expect):
        """Publish `msg`; wait for `expect` = 'setpoint' or 'rejected'."""
        n_sp, n_st = len(col.msgs['setpoint']), len(col.msgs['goal/status'])
        pub.publish(msg)
        if expect == 'setpoint':
            assert spin(executor, lambda: len(col.msgs['setpoint']) > n_sp, 10.0)
        else:
            assert spin(executor, lambda: any(s.status == GoalStatus.STATUS_REJECTED
                                              for s in col.msgs['goal/status'][n_st:]), 10.0)
        return [s for s in col.msgs['goal/status'][n_st:]]

    yield goal, col, send
    goal.destroy_node()


def test_goal_validation_keeps_the_setpoint(goal_rig, executor, spin):
    goal, col, send = goal_rig
    send(_goal((0.35, -0.31, 0.3), GOOD_Q), 'setpoint')
    good = col.msgs['setpoint'][-1]
    assert good.header.frame_id == 'base_link'
    for case, (msg, why) in BAD_GOALS.items():
        statuses = send(msg, 'rejected')
        reason = [s.reason for s in statuses if s.status == GoalStatus.STATUS_REJECTED][0]
        assert reason.startswith(why), (case, reason)   # rejected for its own fault, no other
        assert len(col.msgs['setpoint']) == 1, f'{case}: a set-point was published'
        assert goal._setpoint == good, f'{case}: the set-point changed'
        assert goal.counts['accepted'] == 1
    assert goal.counts['rejected'] == len(BAD_GOALS)
    # Nothing arrives late either.
    spin(executor, lambda: False, 0.3)
    assert len(col.msgs['setpoint']) == 1


def test_goal_normalises_and_transforms(goal_rig, executor, spin):
    goal, col, send = goal_rig
    send(_goal((0.35, -0.31, 0.3), tuple(2.0 * c for c in GOOD_Q)), 'setpoint')
    o = col.msgs['setpoint'][-1].pose.orientation
    assert np.allclose([o.x, o.y, o.z, o.w], GOOD_Q, atol=1e-12)
    assert goal.counts['normalised'] == 1
    assert spin(executor, lambda: any('normalised' in s.reason for s in col.msgs['goal/status']), 5.0)
    send(_goal((0.35, -0.31, 0.4), GOOD_Q, frame='world'), 'setpoint')
    sp = col.msgs['setpoint'][-1]
    assert sp.header.frame_id == 'base_link'
    assert np.allclose([sp.pose.position.x, sp.pose.position.y, sp.pose.position.z], [0.35, -0.31, 0.3])


def test_goal_reach_margin_keeps_goals_off_the_reach_sphere(goal_rig):
    """The reach sphere by hand from Table 1: centre (0, 0, d1 = 0.2) m, radius
    l1 + l2 + l3 = 0.755 m. 3 cm inside it is fine with no margin, not with a 5 cm margin;
    5.5 cm inside passes the margin."""
    goal, col, send = goal_rig
    send(_goal((0.0, -0.725, 0.2), GOOD_Q), 'setpoint')
    [ok] = goal.set_parameters([Parameter('reach_margin', value=0.05)])
    assert ok.successful
    statuses = send(_goal((0.0, -0.725, 0.2), GOOD_Q), 'rejected')
    assert any(s.reason.startswith('position [0.0, -0.725, 0.2] m (base_link) is outside the reach')
               for s in statuses), [s.reason for s in statuses]
    send(_goal((0.0, -0.70, 0.2), GOOD_Q), 'setpoint')
    assert goal.counts['accepted'] == 2 and goal.counts['rejected'] == 1


def test_send_goal_usage_errors():
    exe = os.path.join(INSTALL, 'vsd_controller', 'lib', 'vsd_controller', 'send_goal')
    # (x y z alone is the position-only goal form: valid)
    for args in ([], ['0.3', '0.1'], ['a', 'b', 'c', '--zxy', '0', '0', '0'],
                 ['0.3', '0.1', '0.2', '--zxy', '0', '0', '0', '--quat', '0', '0', '0', '1'],
                 ['0.3', 'nan', '0.2', '--zxy', '0', '0', '0']):
        r = subprocess.run([exe, *args], capture_output=True, text=True, timeout=scaled(30))
        assert r.returncode == 2, (args, r.stdout, r.stderr)
        assert 'usage: send_goal' in r.stderr, (args, r.stderr)


def test_node_set_matches_the_ros_free_runner(context):
    """The nodes compute the same closed loop as vsd_controller.runner (same physics stepper,
    same law), up to the last bits of the set-point's round trip through geometry_msgs."""
    from vsd_controller.runner import Setpoint, run
    system, col = run_fig2(context, 1.0)
    system.close()
    js = col.msgs['joint_states']
    q_nodes = np.array([m.position for m in js])
    t_nodes = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in js])
    ref = run([Setpoint.from_zxy_deg(0.0, X_TARGET, [90.0, 25.0, 0.0])], 1.0, q0=q_nodes[0])
    k = min(len(js), len(ref.t))
    assert k >= 1000
    assert np.allclose(t_nodes[:k], ref.t[:k], atol=1e-12, rtol=0.0)
    assert np.max(np.abs(q_nodes[:k] - ref.q[:k])) < 1e-9
    assert np.max(np.abs(q_nodes[k - 1] - q_nodes[0])) > 0.1, 'the arm must have moved'


def test_timed_sequence_switches_at_its_exact_sim_times(context):
    """Set-points at 0, 0.1 and 0.25 s of sim time (the goal node publishes each
    sequence_lookahead early, stamped with its time): the controller answers the state stamped
    0.1 s, and every later one, with the second, the state at 0.25 s with the third."""
    goal = [Parameter('sequence_times', value=[0.0, 0.1, 0.25]),
            Parameter('sequence_positions', value=[0.35, -0.31, 0.3, 0.34, -0.31, 0.3, 0.34, -0.30, 0.3]),
            Parameter('sequence_orientations_zxy_deg', value=[90.0, 25.0, 0.0] * 3)]
    system, col = run_fig2(context, 0.3, overrides={'goal': goal}, timeout=30.0)
    steps = system.sim.stats['steps']
    system.spin_until(lambda: len(col.msgs['controller/state']) >= steps, scaled(5.0))
    system.close()
    used = {}
    for s in col.msgs['controller/state']:
        p = s.setpoint.position
        used[s.header.stamp.sec * 10**9 + s.header.stamp.nanosec] = (round(p.x, 9), round(p.y, 9))
    stamps = sorted(used)
    assert stamps[0] == 0 and stamps[-1] >= 280_000_000
    assert np.all(np.diff(stamps) == 1_000_000)
    for ns in stamps:
        want = (0.35, -0.31) if ns < 100_000_000 else (0.34, -0.31) if ns < 250_000_000 else (0.34, -0.30)
        assert used[ns] == want, (ns, used[ns])


def test_goal_node_judges_joint_states_in_any_joint_order(context):
    """A JointState with its joints in another order (legal; the controller accepts it)
    gives the same goal errors as the same state in joint order."""
    from vsd_controller.goal_node import GoalNode
    from vsd_ros import wire
    node = GoalNode(context=context, parameter_overrides=[Parameter('settle_time', value=0.0)])
    try:
        goal = PoseStamped()
        goal.header.frame_id = 'base_link'
        goal.pose.position.x, goal.pose.position.y, goal.pose.position.z = X_TARGET
        o = goal.pose.orientation
        o.x, o.y, o.z, o.w = quaternion.to_xyzw(quaternion.from_matrix(R_TARGET))
        assert node.submit(goal)
        q = ArmModel().home + 0.05
        names = [f'joint{i}' for i in range(1, 8)]
        errors = []
        for order in (list(range(7)), [6, 2, 0, 5, 1, 4, 3]):
            msg = wire.JointStateView()
            msg.header = wire.Header(wire.Stamp(1, 0), '')
            msg.name = [names[i] for i in order]
            msg.position = tuple(q[i] for i in order)
            msg.velocity = msg.effort = (0.0,) * 7
            node._status.position_error = node._status.orientation_error = -1.0
            node._on_state(msg)
            errors.append((node._status.position_error, node._status.orientation_error))
        pos, ori_deg = pose_error(*ArmModel().forward(q))
        assert errors[0] == pytest.approx((pos, math.radians(ori_deg)), rel=1e-9)
        assert errors[1] == errors[0]
    finally:
        node.destroy_node()



def test_one_process_puts_controller_and_goal_on_sim_time_unless_told(context, capfd):
    """all_in_one without a params file (the README's `-p arm:=panda` line) warned 'use_sim_time
    not set ... state ages are not judged' (issue 26): beside the sim that owns time, the
    controller and the goal node follow /clock by default; a use_sim_time given is kept."""
    from rclpy.parameter import Parameter
    system = System(context=context)
    try:
        assert system.controller.get_parameter('use_sim_time').value is True
        assert system.goal.get_parameter('use_sim_time').value is True
        system.run_until(0.2, timeout=60.0)
        assert system.controller.counts['answered'] > 0
    finally:
        system.close()
    assert 'use_sim_time not set' not in capfd.readouterr().err
    system = System(context=context, overrides={'controller': [Parameter('use_sim_time', value=False)]})
    try:
        assert system.controller.get_parameter('use_sim_time').value is False
        assert system.goal.get_parameter('use_sim_time').value is True
    finally:
        system.close()
