"""The goal node: validates goal poses and publishes the active set-point.

Subscribes `goal_pose` (geometry_msgs/PoseStamped) and `joint_states` (sim time, and the pose
by forward kinematics, for the status); publishes `setpoint` (PoseStamped in base_link, reliable + transient local, so
a controller started later still gets it) and `~/status` = `goal/status` (vsd_msgs/GoalStatus).

A goal is rejected, with the reason on the log and in the status, when any field is NaN/Inf, the
quaternion is zero, the frame is neither `base_frame` nor `world_frame` (a static transform,
identity by default), or the position is outside the arm's reach; the previous set-point stays
active. A non-unit quaternion is normalised with a warning. A timed sequence of set-points
(`sequence_times`, ...) plays in sim time; each is published `sequence_lookahead` s early (but
not before the one before it is active) and stamped with its switch time, which the
controller honours exactly.
"""
from __future__ import annotations

import bisect
import math
import time

import numpy as np
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from vsd_msgs.msg import GoalStatus

from vsd_controller import setpoint_tf   # issue 14: the set-point as a TF frame
from vsd_core import euler, quaternion
from vsd_core.arm import BASE_FRAME, JointOrder
from vsd_core.kinematics import ArmModel
from vsd_ros import params, qos, robot, wire
from vsd_ros.run import run_node
from vsd_ros.throttle import LogThrottle


SPECS = robot.SPECS + [   # the arm (reach check, forward kinematics): vsd_ros.robot
    params.ParamSpec('world_frame', 'world', 'A second accepted goal frame, related to base_link by world_to_base.'),
    params.ParamSpec('world_to_base', [], "Pose of base_link in world_frame: x, y, z (m), qx, qy, qz, qw. Empty = the robot description's fixed joint to world where it has one, else identity.", length=(0, 7),
                     check=lambda v: None if not v or math.hypot(*v[3:]) > 1e-9 else 'its quaternion qx, qy, qz, qw is zero'),
    params.ParamSpec('position_tolerance', 1e-3, 'Reached when |x - x_d| stays below this, m.', low=0.0, low_exclusive=True),
    params.ParamSpec('orientation_tolerance', math.radians(0.1), 'Reached when the angle of R_d^T R stays below this, rad.', low=0.0, low_exclusive=True),
    params.ParamSpec('settle_time', 0.5, 'Sim time both errors must stay within tolerance before the goal counts as reached, s.', low=0.0),
    params.ParamSpec('reach_margin', 0.0, 'Extra margin inside the arm\'s reach sphere a goal must keep, m.', low=0.0),
    params.ParamSpec('normalize_tolerance', 1e-6, 'A quaternion whose norm differs from 1 by more than this is normalised with a warning.', low=0.0),
    params.ParamSpec('sequence_times', [], 'Timed set-points: switch times in sim time, s, increasing (empty = none). Set at runtime (with the two below, atomically), the new sequence starts at once from its entry whose time has come.'),
    params.ParamSpec('sequence_positions', [], 'Timed set-points: x, y, z per switch time, m, base_link (3 per time).'),
    params.ParamSpec('sequence_orientations_zxy_deg', [], "Timed set-points: the paper's ZXY angles per switch time, deg (3 per time).") ,
    params.ParamSpec('sequence_lookahead', 0.5, 'Publish each timed set-point this much sim time before its switch time (not before the previous one is active: the setpoint topic keeps two), s.', low=0.0, high=60.0),
    params.ParamSpec('status_period', 0.1, 'Sim time between two goal/status messages (and on every change), s.', low=0.0, low_exclusive=True),
    params.ParamSpec('judge_period', 0.01, 'Sim time between two joint states the goal node judges (forward kinematics, errors, reached, goal/status), s (0 = every state). The states between only advance its sim time (timed set-points, the setpoint TF): at 1 kHz judging every state costs ~15 % of a lockstep step.', low=0.0, high=1.0),
    params.ParamSpec('conflict_window', 1.0, 'Two different goals this close in wall time while goal_pose has more than one publisher are reported as conflicting, s (0 = off).', low=0.0, high=60.0),
    params.ParamSpec('warn_period', 1.0, 'Minimum wall time between two log lines of one kind of rejection or conflict (throttle), s.', low=0.0, high=60.0),
] + setpoint_tf.SPECS   # issue 14: tf_period
SEQUENCE = ('sequence_times', 'sequence_positions', 'sequence_orientations_zxy_deg')


class GoalRejected(ValueError):
    """The goal is unusable; the message says why, `kind` groups it for the log throttle."""

    def __init__(self, kind, text):
        super().__init__(text)
        self.kind = kind


class GoalNode(Node):
    """The goal node. `**kwargs` go to rclpy's Node (context, parameter_overrides, ...)."""

    node_name = 'goal'

    def __init__(self, **kwargs):
        super().__init__(self.node_name, **kwargs)
        self.p = params.declare(self, SPECS)
        self.param_specs = SPECS   # main() / System warn of parameters given but not in it
        self._check_sequence(self.p)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.arm = robot.load(self.p)
        self._reach = self.arm.reach        # the chain's own reach (vsd_core.description.reach)
        self._arm_model = ArmModel(model=self.arm.model)    # forward kinematics of the measured state
        self._order = JointOrder(self.arm.joint_names, extra=True)   # state names -> the arm's order
        # Goals may name the base by the description's link name too (panda_link0 = base_link).
        self._base_frames = {BASE_FRAME, self.arm.base_link}
        self._world = self._world_transform(self.p)
        self._xi_d = None               # the active set-point's quaternion [w, x, y, z]
        self._setpoint_t = 0.0         # sim time the set-point becomes active, s
        self._setpoint = None          # the last accepted PoseStamped (base_link)
        self._goal_id = 0
        self._status = GoalStatus(status=GoalStatus.STATUS_IDLE)
        self._status.header.frame_id = BASE_FRAME
        self._within_since = None      # sim time (s) both errors entered tolerance
        self._sim_time = 0.0
        self._last_status_time = -math.inf
        self._next_in_sequence = 0
        self.counts = dict(accepted=0, rejected=0, normalised=0, conflicts=0)
        self._last_goal = None         # (x_d, xi_d, wall time) of the last accepted goal_pose
        self._throttle = LogThrottle(self.get_logger())
        self._pub = self.create_publisher(PoseStamped, 'setpoint', qos.SETPOINT)
        self._tf = setpoint_tf.SetpointTf(self)   # issue 14 hook: the 'setpoint' TF frame
        self._status_pub = self.create_publisher(GoalStatus, '~/status', 10)
        self._goal_sub = self.create_subscription(PoseStamped, 'goal_pose', self._on_goal, 10)
        self._decode_state = wire.JointStateDecoder(
            fallback=lambda data: deserialize_message(data, JointState))   # 1 kHz: CDR bytes, not rclpy objects
        self._judged_ns = self._next_judge_ns = None   # stamps of the last judged state, the next due
        self.create_subscription(JointState, 'joint_states', self._on_raw_state,
                                 qos.NEWEST, raw=True)   # CDR bytes, see vsd_ros.wire; the newest state is the one to judge
        self._play_sequence(0.0)
        self._publish_status()
        timed = len(self.p['sequence_times'])
        self.get_logger().info(
            f"goal node of {self.arm.label}: goals on {self._goal_sub.topic_name} in "
            f"'{BASE_FRAME}' or '{self.p['world_frame']}', set-points on {self._pub.topic_name}, "
            f"status on {self._status_pub.topic_name}" + (f', {timed} timed set-points' if timed else ''))

    # ---- validation ------------------------------------------------------------------------
    def validate(self, msg):
        """Return (x_d (3,), xi_d (4,) [w,x,y,z], warning) in base_link, or raise GoalRejected."""
        p, o = msg.pose.position, msg.pose.orientation
        x = np.array([p.x, p.y, p.z])
        q_xyzw = np.array([o.x, o.y, o.z, o.w])
        if not np.all(np.isfinite(x)):
            raise GoalRejected('non-finite', f'position has NaN/Inf: {x.tolist()}')
        if not np.all(np.isfinite(q_xyzw)):
            raise GoalRejected('non-finite', f'orientation has NaN/Inf: {q_xyzw.tolist()}')
        norm = float(np.linalg.norm(q_xyzw))
        if norm < 1e-9:
            raise GoalRejected('zero quaternion', 'orientation is the zero quaternion')
        warning = ''
        if abs(norm - 1.0) > self.p['normalize_tolerance']:
            warning = f'orientation quaternion had norm {norm:.6g}; normalised'
        xi = quaternion.from_xyzw(q_xyzw / norm)
        frame = msg.header.frame_id
        if frame in self._base_frames:
            pass
        elif frame == self.p['world_frame'] and frame:
            t, xi_wb, R_wb = self._world
            x = R_wb.T @ (x - t)                                  # world -> base_link
            xi = quaternion.multiply(quaternion.conjugate(xi_wb), xi)
        elif not frame:
            raise GoalRejected('frame', f"empty frame_id: say '{BASE_FRAME}' or '{self.p['world_frame']}'")
        else:
            raise GoalRejected('frame', f"unknown frame '{frame}': accepted are '{BASE_FRAME}' and '{self.p['world_frame']}'")
        why = self._reach.why_not(x, margin=self.p['reach_margin'])
        if why:
            raise GoalRejected('reach', f'position {np.round(x, 4).tolist()} m (base_link) is {why}')
        return x, xi, warning

    def _world_transform(self, p):
        """(t (3,) m, xi_wb, R_wb) of base_link in the world frame, from `world_to_base` (empty:
        the description's fixed root joint, else identity)."""
        pose = p['world_to_base'] or self.arm.world_to_base or (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
        xi_wb = quaternion.normalize(quaternion.from_xyzw(pose[3:]))
        return np.asarray(pose[:3], dtype=float), xi_wb, quaternion.to_matrix(xi_wb)

    def submit(self, msg, activation_time=None, source='goal_pose'):
        """Validate and, if good, publish `msg` as the set-point; return True if accepted."""
        try:
            x, xi, warning = self.validate(msg)
        except GoalRejected as e:
            self.counts['rejected'] += 1
            self._log('error', f'rejected {e.kind}', f'{source} rejected: {e}; the set-point stays unchanged')
            # The rejection is announced once; the status then goes back to the active goal's.
            previous = self._status.status, self._status.goal_stamp
            self._status.reason = str(e)
            self._status.status = GoalStatus.STATUS_REJECTED
            self._status.goal_stamp = msg.header.stamp     # whose goal was rejected
            self._publish_status()
            self._status.status, self._status.goal_stamp = previous
            return False
        if warning:
            self.counts['normalised'] += 1
            self._log('warning', 'normalised', f'{source}: {warning}')
        if source == 'goal_pose':
            conflict = self._conflict(x, xi)
            warning = '; '.join(w for w in (warning, conflict) if w)
        sp = PoseStamped()
        sp.header.frame_id = BASE_FRAME
        t = self._sim_time if activation_time is None else max(activation_time, 0.0)
        sp.header.stamp.sec, sp.header.stamp.nanosec = divmod(round(t * 1e9), 1_000_000_000)
        sp.pose.position.x, sp.pose.position.y, sp.pose.position.z = (float(v) for v in x)
        o = sp.pose.orientation
        o.x, o.y, o.z, o.w = (float(v) for v in quaternion.to_xyzw(xi))
        self._setpoint = sp
        self._xi_d = xi
        self._setpoint_t = t
        self._goal_id += 1
        self.counts['accepted'] += 1
        self._within_since = None
        self._status.reason = warning
        self._status.status = GoalStatus.STATUS_ACTIVE
        self._status.goal_stamp = msg.header.stamp     # the sender's key to this goal
        self._pub.publish(sp)
        self.get_logger().info(f'set-point {self._goal_id} from {source} at t = {t:.3f} s: '
                               f'x_d = {np.round(x, 4).tolist()} m, xi_d = {np.round(xi, 4).tolist()}')
        self._publish_status()
        return True

    def _on_goal(self, msg):
        self.submit(msg)

    def _conflict(self, x, xi):
        """A reason if this goal contradicts one accepted just before from another publisher.

        rclpy 7.1.6 gives no publisher gid with a message (and message-info callbacks fail
        under the EventsExecutor), so the source is inferred from the graph: two different
        goals within `conflict_window` s while goal_pose has more than one publisher.
        """
        now = time.monotonic()
        last, self._last_goal = self._last_goal, (x, xi, now)
        if last is None or now - last[2] > self.p['conflict_window']:
            return ''
        same = np.allclose(x, last[0], rtol=0.0, atol=1e-9) and abs(float(np.dot(xi, last[1]))) > 1.0 - 1e-12
        if same:
            return ''
        publishers = self.get_publishers_info_by_topic(self._goal_sub.topic_name)
        if len(publishers) < 2:
            return ''
        self.counts['conflicts'] += 1
        names = ', '.join(sorted(f"{p.node_namespace.rstrip('/')}/{p.node_name}" for p in publishers))
        reason = (f'conflicting goals: {len(publishers)} publishers on {self._goal_sub.topic_name} '
                  f'({names}) sent different goals {now - last[2]:.3f} s apart; the latest wins')
        self._log('warning', 'conflict', reason)
        return reason

    def _log(self, level, kind, text):
        """Log `text`, at most once per `warn_period` per `kind` (a goal flood must not flood the log)."""
        self._throttle(level, kind, text, self.p['warn_period'])

    # ---- sequence ----------------------------------------------------------------------
    @staticmethod
    def _check_sequence(p):
        n = len(p['sequence_times'])
        if len(p['sequence_positions']) != 3 * n or len(p['sequence_orientations_zxy_deg']) != 3 * n:
            raise ValueError(f'invalid parameters: a sequence of {n} times needs {3 * n} '
                             'sequence_positions and sequence_orientations_zxy_deg values')
        if any(b <= a for a, b in zip(p['sequence_times'], p['sequence_times'][1:])):
            raise ValueError('invalid parameters: sequence_times must increase')

    def _play_sequence(self, now):
        """Publish the timed set-points due within `sequence_lookahead` of `now`, each only once
        the one before it is active: `setpoint` keeps two (the active one and the next), and a
        third ahead would push the active one out of the controller's history."""
        times = self.p['sequence_times']
        while (self._next_in_sequence < len(times)
               and times[self._next_in_sequence] - self.p['sequence_lookahead'] <= now
               and (self._next_in_sequence == 0 or times[self._next_in_sequence - 1] <= now)):
            i = self._next_in_sequence
            self._next_in_sequence += 1
            msg = PoseStamped()
            msg.header.frame_id = BASE_FRAME
            x = self.p['sequence_positions'][3 * i:3 * i + 3]
            msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = x
            xi = euler.zxy_to_quaternion(np.radians(self.p['sequence_orientations_zxy_deg'][3 * i:3 * i + 3]))
            o = msg.pose.orientation
            o.x, o.y, o.z, o.w = (float(v) for v in quaternion.to_xyzw(xi))
            self.submit(msg, activation_time=times[i], source=f'sequence[{i}] (t = {times[i]} s)')

    # ---- status ------------------------------------------------------------------------
    def _on_raw_state(self, data):
        """A joint state as CDR bytes: judged when `judge_period` is due (or time went back: a
        new sim), else only its stamp read (the header's first 8 bytes after the 4-byte CDR
        encapsulation) to advance the sim time."""
        stamp = wire.header_stamp(data)
        if stamp is not None:
            ns = stamp[0] * 1_000_000_000 + stamp[1]
            if self._next_judge_ns is not None and self._judged_ns <= ns < self._next_judge_ns:
                self._advance(*stamp)
                return
            self._judged_ns, self._next_judge_ns = ns, ns + round(self.p['judge_period'] * 1e9)
        self._on_state(self._decode_state(data))

    def _advance(self, sec, nanosec):
        """The sim time of a state: timed set-points, the setpoint TF; True if a set-point is
        active to judge against."""
        t = sec + 1e-9 * nanosec
        self._sim_time = t
        self._play_sequence(t)
        if self._setpoint is None or t < self._setpoint_t:
            if t - self._last_status_time >= self.p['status_period']:
                self._publish_status()   # idle is said too, every status_period
            return False   # nothing to judge yet, or a timed set-point before its switch time
        self._tf.publish(sec * 1_000_000_000 + nanosec, self._setpoint)   # issue 14 hook
        return True

    def _on_state(self, msg):
        if not self._advance(msg.header.stamp.sec, msg.header.stamp.nanosec):
            return
        t = self._sim_time
        try:
            index = self._order.index(msg.name)
        except ValueError as e:
            # Malformed states are the controller's to reject; no status from them. Another
            # arm's names are said here too: the goal would never be judged reached.
            self._log('warning', 'names', f'joint_states not judged: {e}; is the sim running another arm? '
                                          f'(this goal node: {self.arm.label})')
            return
        if len(msg.position) != len(msg.name):
            return
        q = np.asarray(msg.position, dtype=float)
        if index is not None:
            q = q[index]
        if not np.isfinite(q).all():
            return
        x, R = self._arm_model.forward(q)
        sp = self._setpoint.pose.position
        pos_err = math.dist(x, (sp.x, sp.y, sp.z))
        ori_err = quaternion.angle(quaternion.error(self._xi_d, quaternion.from_matrix(R)))  # theta~ of R_d^T R, Eq. (9), (2)
        self._status.position_error, self._status.orientation_error = pos_err, ori_err
        # The objective x = x_d, Eq. (12) xi~ = [+-1, 0] (theta~ = 0), within the tolerances.
        inside = pos_err < self.p['position_tolerance'] and ori_err < self.p['orientation_tolerance']
        changed = False
        if inside:
            if self._within_since is None:
                self._within_since = t
            held = t - self._within_since
            self._status.time_within_tolerance = held
            if held >= self.p['settle_time'] and self._status.status == GoalStatus.STATUS_ACTIVE:
                self._status.status = GoalStatus.STATUS_REACHED
                changed = True
                self.get_logger().info(f'set-point {self._goal_id} reached at t = {t:.3f} s '
                                       f'(|e_p| = {pos_err:.2e} m, theta~ = {math.degrees(ori_err):.3f} deg)')
        else:
            self._within_since = None
            self._status.time_within_tolerance = 0.0
            if self._status.status == GoalStatus.STATUS_REACHED:
                self._status.status = GoalStatus.STATUS_ACTIVE
                changed = True
        if changed or t - self._last_status_time >= self.p['status_period']:
            self._publish_status()

    def _publish_status(self):
        s = self._status
        s.header.stamp.sec, s.header.stamp.nanosec = divmod(round(self._sim_time * 1e9), 1_000_000_000)
        s.goal_id = self._goal_id
        if self._setpoint is not None:
            s.setpoint = self._setpoint
        s.position_tolerance = self.p['position_tolerance']
        s.orientation_tolerance = self.p['orientation_tolerance']
        self._last_status_time = self._sim_time
        self._status_pub.publish(s)

    def _on_set_parameters(self, changes):
        new, reason = params.update(SPECS, self.p, changes)
        if new is not None:
            try:
                self._check_sequence(new)
            except ValueError as e:
                new, reason = None, str(e)
        if new is None:
            self.get_logger().warning(f'parameter change rejected: {reason}')
            return SetParametersResult(successful=False, reason=reason)
        old, self.p = self.p, new
        self._world = self._world_transform(new)
        if any(new[k] != old[k] for k in SEQUENCE):
            # A new sequence starts at once, from its entry whose time has come (if any).
            self._next_in_sequence = max(0, bisect.bisect_right(new['sequence_times'], self._sim_time) - 1)
            self._play_sequence(self._sim_time)
        return SetParametersResult(successful=True)


def main(args=None):
    return run_node(GoalNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
