"""Fault suite, states: a malformed `joint_states` message is never turned into torque (the
controller rejects it with its reason and answers the next good one); joints in another order
are reordered; a stale state (sim paused or killed) stops the commands within state_timeout,
said on the log, and commanding resumes with fresh states. Rows of docs/FAULTS.md."""
import math
import os
import signal
import time

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool
from vsd_msgs.msg import ControllerState, EffortCommand

from vsd_core.arm import JOINT_NAMES
from harness import scaled

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PRODUCTION = os.path.join(REPO, 'config', 'vsd.yaml')
DATA_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
Q0 = np.radians([0.0, 30.0, 0.0, 60.0, 0.0, 0.0, 0.0])      # the home keyframe
QD0 = np.array([0.1, -0.2, 0.05, 0.0, 0.3, -0.1, 0.02])
NAMES = list(JOINT_NAMES)


def joint_state(ms, q=Q0, qdot=QD0, names=NAMES):
    m = JointState(name=list(names), position=[float(v) for v in q],
                   velocity=[float(v) for v in qdot])
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(ms * 1_000_000, 1_000_000_000)
    return m


def stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


@pytest.fixture
def ctl(context, executor, spin, collector):
    """A controller node fed by a test-side stand-in for the sim."""
    from vsd_controller.controller_node import ControllerNode
    node = ControllerNode(context=context)
    executor.add_node(node)
    col = collector({'effort_command': EffortCommand, 'controller/state': ControllerState})
    pub = col.node.create_publisher(JointState, 'joint_states', DATA_QOS)
    sp_pub = col.node.create_publisher(PoseStamped, 'setpoint', QoSProfile(
        depth=2, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    assert spin(executor, lambda: pub.get_subscription_count() > 0, 10.0)

    class Rig:
        controller, commands, states = node, col.msgs['effort_command'], col.msgs['controller/state']
        setpoint_pub = sp_pub

        def send(self, msg):
            """Publish a state; return its command, or None once the controller rejected it."""
            rejected, n = node.counts['rejected_states'], len(self.commands)
            pub.publish(msg)
            answered = lambda: [c for c in self.commands[n:] if stamp_ns(c) == stamp_ns(msg)]  # noqa: E731
            assert spin(executor, lambda: answered() or node.counts['rejected_states'] > rejected, 10.0)
            got = answered()
            return got[-1] if got else None

    yield Rig()
    node.destroy_node()


@pytest.fixture
def no_compiled_law(monkeypatch):
    """The state of a tree whose C extension vsd_controller._fastlaw did not build."""
    from vsd_controller import fast_law
    monkeypatch.setattr(fast_law, '_fastlaw', None)
    monkeypatch.setattr(fast_law, 'BUILD_ERROR', "No module named 'vsd_controller._fastlaw'")
    monkeypatch.setattr(fast_law, '_warned', [])


@pytest.mark.filterwarnings('ignore:vsd_controller._fastlaw is not built')
def test_without_the_compiled_law_the_controller_warns_and_gives_the_reference_torque(capfd, no_compiled_law, ctl):
    """The extension missing: said once on the log at start-up, and every command is the numpy
    reference law's, bit for bit (the hold pose: the first state's)."""
    from vsd_core import quaternion
    from vsd_core.kinematics import ArmModel
    from vsd_controller.law import VsdLaw
    node = ctl.controller
    assert not node.law.compiled
    got = [ctl.send(joint_state(ms, Q0 + 0.01 * ms, QD0)) for ms in (1, 2, 3)]
    err = capfd.readouterr().err
    assert err.count('vsd_controller._fastlaw is not built') == 1 and 'runs in numpy' in err, err
    ref = VsdLaw(ArmModel(model=node.arm.model), node.law.gains, node.law.options)
    x, R = ArmModel(model=node.arm.model).forward(Q0 + 0.01)
    for ms, cmd in zip((1, 2, 3), got):
        tau = ref.compute(Q0 + 0.01 * ms, QD0, x, quaternion.from_matrix(R)).tau
        assert np.array_equal(np.array(cmd.effort), tau)


def _reordered(ms, order):
    return joint_state(ms, Q0[order], QD0[order], [NAMES[i] for i in order])


BAD_STATES = {
    'unknown-names': (lambda: joint_state(2, names=[f'j{i}' for i in range(7)]), 'joint names'),
    'missing-joint': (lambda: joint_state(2, Q0[:6], QD0[:6], NAMES[:6]), 'joint names'),
    'duplicate-name': (lambda: joint_state(2, names=NAMES[:6] + ['joint1']), 'joint names'),
    'short-position': (lambda: joint_state(2, Q0[:6]), 'expected 7 positions and velocities, got 6 and 7'),
    'long-position': (lambda: joint_state(2, np.r_[Q0, 1.0]), 'got 8 and 7'),
    'no-velocity': (lambda: joint_state(2, qdot=[]), 'got 7 and 0'),
    'nan-position': (lambda: joint_state(2, np.r_[Q0[:3], np.nan, Q0[4:]]), 'non-finite'),
    'inf-velocity': (lambda: joint_state(2, qdot=np.r_[QD0[:6], -np.inf]), 'non-finite'),
    'duplicate-stamp': (lambda: joint_state(1), 'duplicate stamp t = 0.001000 s'),
    'out-of-order-stamp': (lambda: joint_state(0), 'out-of-order stamp t = 0.000000 s'),
}


@pytest.mark.parametrize('case', list(BAD_STATES))
def test_bad_state_is_rejected_and_the_next_good_one_answered(ctl, executor, spin, case, capfd):
    make, reason = BAD_STATES[case]
    first = ctl.send(joint_state(1))
    assert first is not None
    assert ctl.send(make()) is None                           # no torque from it
    assert ctl.controller.counts['rejected_states'] == 1
    assert len(ctl.commands) == 1 and len(ctl.states) == 1
    err = capfd.readouterr().err
    assert 'joint_states rejected' in err and reason in err, err
    nxt = ctl.send(joint_state(3))                            # still answering
    assert nxt is not None and ctl.controller.counts['answered'] == 2
    # Only the good states were answered: a command (or state) for the bad one would have been
    # published before the answer to t = 3 ms, so by now it would be here.
    assert [stamp_ns(c) for c in ctl.commands] == [1_000_000, 3_000_000]
    assert spin(executor, lambda: any(stamp_ns(s) == 3_000_000 for s in ctl.states), 10.0)
    assert [stamp_ns(s) for s in ctl.states] == [1_000_000, 3_000_000]
    for c in (first, nxt):
        tau = np.array(c.effort)
        assert np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= ctl.controller.p['effort_limits'])


def test_joints_in_another_order_are_reordered(ctl):
    """The same state with the joints shuffled gives the identical command (in joint1..7 order)."""
    ref = ctl.send(joint_state(1))
    shuffled = ctl.send(_reordered(2, [6, 2, 0, 5, 1, 4, 3]))
    back = ctl.send(joint_state(3))
    reversed_ = ctl.send(_reordered(4, list(range(6, -1, -1))))
    assert ctl.controller.counts['rejected_states'] == 0
    for c in (shuffled, back, reversed_):
        assert list(c.name) == NAMES
        assert np.array_equal(np.array(c.effort), np.array(ref.effort))


@pytest.mark.parametrize('case', ['nan-position', 'world-frame', 'zero-quaternion'])
def test_bad_setpoint_on_the_setpoint_topic_is_rejected(ctl, executor, spin, case, capfd):
    """Defence in depth: the controller checks set-points again and keeps the active one."""
    good = PoseStamped()                                     # stamp 0: active from the next state
    good.header.frame_id = 'base_link'
    good.pose.position.x, good.pose.position.y, good.pose.position.z = 0.35, -0.31, 0.25
    good.pose.orientation.x, good.pose.orientation.w = math.sqrt(0.5), math.sqrt(0.5)
    ctl.setpoint_pub.publish(good)
    deadline, ms = time.monotonic() + scaled(10.0), 0
    while not (ctl.states and ctl.states[-1].setpoint_active):   # answer states until it is active
        assert time.monotonic() < deadline, 'the good set-point never became active'
        ms += 1
        assert ctl.send(joint_state(ms)) is not None
    ref = ctl.commands[-1]
    active = ctl.controller._active
    x_good = [good.pose.position.x, good.pose.position.y, good.pose.position.z]
    assert np.array_equal(active[0], x_good)
    m = PoseStamped()
    m.header.frame_id = 'world' if case == 'world-frame' else 'base_link'
    m.pose.position.x, m.pose.position.y, m.pose.position.z = (float('nan') if case == 'nan-position' else 0.3, -0.3, 0.3)
    m.pose.orientation.w = 0.0 if case == 'zero-quaternion' else 1.0   # the message default is 1
    ctl.setpoint_pub.publish(m)
    assert spin(executor, lambda: ctl.controller.counts['rejected_setpoints'] == 1, 10.0)
    after = ctl.send(joint_state(ms + 1))
    assert after is not None and ctl.controller.counts['rejected_setpoints'] == 1
    assert ctl.controller._active is active                  # the active set-point is unchanged
    assert np.array_equal(active[0], x_good)
    assert ctl.states[-1].setpoint_active is True
    p = ctl.states[-1].setpoint.position
    assert [p.x, p.y, p.z] == x_good                         # ... and it is what the controller uses
    assert np.array_equal(np.array(after.effort), np.array(ref.effort))   # same state, same torque
    assert 'setpoint rejected' in capfd.readouterr().err


# ---- old states ----------------------------------------------------------------------------
def test_state_older_than_max_state_age_is_not_answered(context, executor, spin, collector, capfd):
    """With use_sim_time the controller judges a state's age by /clock: 10 ms behind the clock
    (max_state_age 5 ms) it is not answered (counted, WARN); 4 ms behind and level with the
    clock it is. ControllerStatus reports it, and the states in between as skipped. A state
    seconds away from the clock (another sim's, before its /clock) is answered, not judged."""
    from rclpy.parameter import Parameter
    from rosgraph_msgs.msg import Clock
    from vsd_controller.controller_node import ControllerNode
    from vsd_msgs.msg import ControllerStatus
    node = ControllerNode(context=context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('status_period', value=0.05)])
    executor.add_node(node)
    try:
        col = collector({'effort_command': EffortCommand, 'controller/status': ControllerStatus})
        pub = col.node.create_publisher(JointState, 'joint_states', DATA_QOS)
        clock = col.node.create_publisher(Clock, '/clock', 10)
        commands = col.msgs['effort_command']
        assert spin(executor, lambda: pub.get_subscription_count() > 0 and clock.get_subscription_count() > 0, 10.0)

        def at(ms):
            m = Clock()
            m.clock.sec, m.clock.nanosec = divmod(ms * 1_000_000, 1_000_000_000)
            clock.publish(m)
            assert spin(executor, lambda: node.get_clock().now().nanoseconds == ms * 1_000_000, 10.0)

        def send(ms):
            n_answered, n_old = node.counts['answered'], node.counts['too_old_states']
            pub.publish(joint_state(ms))
            assert spin(executor, lambda: node.counts['answered'] > n_answered
                        or node.counts['too_old_states'] > n_old, 10.0)
            return node.counts['answered'] > n_answered

        at(1000)
        assert not send(990)              # 10 ms old: not answered
        assert send(996) and send(1000)   # 4 ms old, and level with the clock
        assert spin(executor, lambda: len(commands) >= 2, 10.0)
        assert [stamp_ns(c) // 1_000_000 for c in commands] == [996, 1000]
        assert node.counts['too_old_states'] == 1 and node.counts['skipped_states'] == 5 + 3
        at(5000)
        assert send(1001)                 # 4 s behind: another clock, not a latency
        status = col.msgs['controller/status']
        assert spin(executor, lambda: status and status[-1].states_answered == 3, 10.0)
        s = status[-1]
        assert s.too_old_states == 1 and s.skipped_states == 8 and s.max_state_age == 0.005
        assert not s.stale
    finally:
        node.destroy_node()
    err = capfd.readouterr().err
    assert 'joint_states t = 0.990 s not answered: 10.0 ms old (> max_state_age 5 ms)' in err
    assert 'state ages are not judged' in err


# ---- stale states --------------------------------------------------------------------------
def test_paused_sim_makes_the_state_stale_and_resume_recovers(context, capfd):
    """Pause the sim through its service: no command after state_timeout, 'stale' on the log;
    resume: the controller commands again and lockstep continues without a command timeout."""
    from vsd_bringup.system import System
    system = System(param_files=[PRODUCTION], context=context)
    node = rclpy.create_node('pauser', context=context)
    commands = []
    node.create_subscription(EffortCommand, 'effort_command', commands.append, QoSProfile(depth=1000))
    client = node.create_client(SetBool, 'sim/pause')
    system.add_node(node)
    ctl, sim = system.controller, system.sim

    def call(paused):
        future = client.call_async(SetBool.Request(data=paused))
        assert system.spin_until(future.done, scaled(10.0))
        return future.result()

    try:
        assert system.spin_until(lambda: client.service_is_ready() and sim.physics.time >= 0.05, scaled(10.0))
        assert call(True).success
        system.spin_until(lambda: False, scaled(0.1))
        n_cmd, t_paused = len(commands), sim.physics.time
        assert system.spin_until(lambda: ctl._stale, scaled(3.0)), 'the controller never said stale'
        system.spin_until(lambda: False, scaled(0.3))
        assert len(commands) == n_cmd and sim.physics.time == t_paused
        assert call(False).success
        assert system.spin_until(lambda: sim.physics.time >= t_paused + 0.05, scaled(10.0))
        assert not ctl._stale and len(commands) > n_cmd + 40
        assert sim.stats['command_timeouts'] == 0
    finally:
        system.close()
    err = capfd.readouterr().err
    assert 'joint_states stale' in err and 'not commanding until fresh states arrive' in err
    assert 'joint_states resumed: commanding again' in err


def test_killed_sim_makes_the_state_stale_and_a_new_sim_is_controlled(processes, collector, executor, spin):
    """Multi-process: SIGKILL the sim mid-run; the controller stops commanding and says so; a
    new sim process (its time starts again at 0) is controlled from its first state."""
    ros = ['--ros-args', '--params-file', PRODUCTION]
    col = collector({'effort_command': EffortCommand, 'joint_states': JointState})
    sim = processes('vsd_sim', 'sim_node', *ros)
    controller = processes('vsd_controller', 'controller_node', *ros)
    commands = col.msgs['effort_command']
    spin_a_bit = lambda: executor.spin_once(timeout_sec=0.02)  # noqa: E731
    assert spin(executor, lambda: len(commands) > 200, 30.0), controller.output
    assert sim.kill(signal.SIGKILL) == -signal.SIGKILL
    assert controller.wait_for('joint_states stale', 10.0, spin_a_bit), controller.output
    spin(executor, lambda: False, 0.3)
    n_cmd = len(commands)
    spin(executor, lambda: False, 0.5)
    assert len(commands) == n_cmd, 'commands after the state went stale'
    assert controller.popen.poll() is None
    last_old = stamp_ns(commands[-1])
    processes('vsd_sim', 'sim_node', *ros)
    assert controller.wait_for('joint_states resumed', 15.0, spin_a_bit), controller.output
    assert spin(executor, lambda: len(commands) > n_cmd + 200, 30.0), controller.output
    new = commands[n_cmd:]
    assert stamp_ns(new[0]) < last_old                      # the new sim's time started over
    assert 'a new sim, starting over' in controller.output
    tau = np.array([list(c.effort) for c in new])
    assert np.all(np.isfinite(tau))
    assert 'Traceback' not in controller.output
