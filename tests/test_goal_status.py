"""The goal node's status, driven through its topics by synthetic joint states: the errors it
reports, both tolerances, settle_time in sim time, reached -> active when the arm leaves the
tolerance or a new goal arrives.

Every goal is put a known distance from the pose of a fixed joint state, computed by the numpy
DH oracle and MuJoCo's quaternion functions, so each expected error is written down by hand.
"""
import math

import mujoco
import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from vsd_msgs.msg import GoalStatus

from vsd_core import arm, dh

DESC = arm.load_description()
Q0 = np.array(DESC.home) + np.array([0.1, -0.2, 0.15, 0.3, -0.1, 0.2, -0.25])
X0, R0 = dh.forward(DESC.dh, Q0)
SETTLE = 0.195              # s; states come every 10 ms, so reached at the 20th state after entry
POS_TOL = 1e-3              # m
ORI_TOL = math.radians(0.1)
AXIS = np.array([1.0, 2.0, 3.0]) / math.sqrt(14.0)   # an axis with no symmetry
ACTIVE, REACHED = GoalStatus.STATUS_ACTIVE, GoalStatus.STATUS_REACHED


def goal_near(dx=(0.0, 0.0, 0.0), angle_deg=0.0):
    """A goal at X0 + dx whose orientation is R0 turned by angle_deg about AXIS: its
    position error at Q0 is |dx|, its orientation error angle_deg, exactly."""
    turn = np.zeros(4)
    mujoco.mju_axisAngle2Quat(turn, AXIS, math.radians(angle_deg))
    q0 = np.zeros(4)
    mujoco.mju_mat2Quat(q0, R0.reshape(9))
    q = np.zeros(4)
    mujoco.mju_mulQuat(q, q0, turn)
    m = PoseStamped()
    m.header.frame_id = 'base_link'
    m.pose.position.x, m.pose.position.y, m.pose.position.z = (X0 + np.asarray(dx)).tolist()
    o = m.pose.orientation
    o.w, o.x, o.y, o.z = q.tolist()
    return m


@pytest.fixture
def goal(context, executor, spin, collector):
    """A goal node (settle_time 0.195 s, status at every state) and a test node that sends
    goals and joint states and returns the status each one produced."""
    from vsd_controller.goal_node import GoalNode
    node = GoalNode(context=context, parameter_overrides=[
        Parameter('settle_time', value=SETTLE), Parameter('position_tolerance', value=POS_TOL),
        Parameter('orientation_tolerance', value=ORI_TOL), Parameter('status_period', value=1e-3)])
    executor.add_node(node)
    col = collector({'goal/status': GoalStatus})
    statuses = col.msgs['goal/status']
    goal_pub = col.node.create_publisher(PoseStamped, 'goal_pose', 10)
    state_pub = col.node.create_publisher(JointState, 'joint_states',
                                          QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    assert spin(executor, lambda: goal_pub.get_subscription_count() > 0
                and state_pub.get_subscription_count() > 0, 10.0)

    class Rig:
        t_ms = 1000                 # sim time of the next state, ms

        def send(self, msg):
            """Publish a goal; return the status that announces it (ACTIVE, its set-point)."""
            n = len(statuses)
            goal_pub.publish(msg)
            p = msg.pose.position

            def announced():
                return any(s.status == ACTIVE and np.allclose(
                    [s.setpoint.pose.position.x, s.setpoint.pose.position.y, s.setpoint.pose.position.z],
                    [p.x, p.y, p.z], rtol=0.0, atol=1e-15) for s in statuses[n:])
            assert spin(executor, announced, 10.0), 'the goal was not announced'
            return statuses[-1]

        def state(self, q=Q0):
            """Publish the joint state `q` at the next 10 ms of sim time; return its status."""
            t = self.t_ms
            self.t_ms += 10
            m = JointState(name=list(arm.JOINT_NAMES), position=[float(v) for v in q],
                           velocity=[0.0] * 7, effort=[0.0] * 7)
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(t * 1_000_000, 1_000_000_000)

            def judged():
                return any((s.header.stamp.sec, s.header.stamp.nanosec) == (m.header.stamp.sec, m.header.stamp.nanosec)
                           for s in statuses)
            state_pub.publish(m)
            assert spin(executor, judged, 10.0), f'no status for the state at t = {t} ms'
            return [s for s in statuses if (s.header.stamp.sec, s.header.stamp.nanosec)
                    == (m.header.stamp.sec, m.header.stamp.nanosec)][-1]

        def states(self, n, q=Q0):
            return [self.state(q) for _ in range(n)]

    yield Rig()
    node.destroy_node()


def test_idle_is_published_before_the_first_goal_and_the_start_is_said(capfd, goal):
    """goal/status says idle for the states before any goal (issue 26: nothing came before
    the first goal, the documented idle was never seen), and the node logs a start-up line."""
    for status in goal.states(3):
        assert status.status == GoalStatus.STATUS_IDLE and status.goal_id == 0
    started = capfd.readouterr().err
    assert "goal node of the paper's arm" in started and 'goals on /goal_pose' in started, started
    active = goal.send(goal_near((0.01, 0.0, 0.0)))
    assert active.status == ACTIVE and active.goal_id == 1


def test_reported_errors_are_the_distances_to_the_goal(goal):
    goal.send(goal_near(dx=(0.0003, -0.0004, 0.0012), angle_deg=0.07))
    s = goal.state()
    assert s.position_error == pytest.approx(0.0013, abs=1e-12)      # |(0.3, -0.4, 1.2)| mm
    assert s.orientation_error == pytest.approx(math.radians(0.07), abs=1e-10)
    assert s.position_tolerance == POS_TOL and s.orientation_tolerance == pytest.approx(ORI_TOL)


def test_reached_only_after_settle_time_within_both_tolerances(goal):
    goal.send(goal_near(dx=(0.0006, 0.0, 0.0), angle_deg=0.05))
    statuses = goal.states(25)
    held = [s.time_within_tolerance for s in statuses]
    np.testing.assert_allclose(held, 0.01 * np.arange(25), atol=1e-9)  # from the first state on
    kinds = [s.status for s in statuses]
    assert kinds[:20] == [ACTIVE] * 20, kinds     # held 0 .. 0.19 s < settle_time 0.195 s
    assert kinds[20:] == [REACHED] * 5, kinds     # held 0.20 s >= 0.195 s


@pytest.mark.parametrize('dx, angle_deg', [((0.0, 0.0011, 0.0), 0.05), ((0.0005, 0.0, 0.0), 0.11)],
                         ids=['position-outside', 'orientation-outside'])
def test_never_reached_while_one_error_is_outside_its_tolerance(goal, dx, angle_deg):
    goal.send(goal_near(dx=dx, angle_deg=angle_deg))
    statuses = goal.states(30)
    assert all(s.status == ACTIVE and s.time_within_tolerance == 0.0 for s in statuses)


def test_reached_goes_back_to_active_when_the_arm_leaves_the_tolerance(goal):
    goal.send(goal_near(dx=(0.0006, 0.0, 0.0)))
    assert goal.states(21)[-1].status == REACHED
    q_away = Q0 + np.array([0.0, 0.0, 0.0, 0.02, 0.0, 0.0, 0.0])     # ~ cm away
    away = goal.state(q_away)
    assert away.status == ACTIVE and away.time_within_tolerance == 0.0
    assert away.position_error > 5 * POS_TOL
    back = goal.states(21)
    assert [s.status for s in back] == [ACTIVE] * 20 + [REACHED]     # the settle time again


def test_a_new_goal_is_active_and_settles_again_even_inside_the_tolerance(goal):
    """reached -> active on a new goal, and the new goal's settle time starts with it, though the
    arm is already inside the new goal's tolerance."""
    goal.send(goal_near(dx=(0.0006, 0.0, 0.0)))
    assert goal.states(21)[-1].status == REACHED
    announced = goal.send(goal_near(dx=(0.0, 0.0006, 0.0)))           # 0.6 mm the other way
    assert announced.status == ACTIVE
    statuses = goal.states(21)
    assert [s.status for s in statuses] == [ACTIVE] * 20 + [REACHED]
    assert statuses[0].time_within_tolerance == 0.0
