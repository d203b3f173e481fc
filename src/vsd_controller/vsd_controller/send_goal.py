"""send_goal: publish one goal pose on `goal_pose` and optionally wait for the goal status.

Examples (positions in m; orientation as a quaternion x y z w or the paper's ZXY angles, deg):
  send_goal 0.35 -0.31 0.3 --zxy 90 25 0 --wait
  send_goal 0.35 -0.31 0.3 --quat 0.5 0.5 0.5 0.5 --frame world

Exit status: 0 sent (or reached, with --wait); 1 rejected or not reached before --timeout;
2 bad arguments.
"""
from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.qos import QoSProfile
from vsd_msgs.msg import GoalStatus

from vsd_controller.spin import rcl_reason
from vsd_core import euler, quaternion
from vsd_core.arm import BASE_FRAME


def parse_args(argv):
    ap = argparse.ArgumentParser(prog='send_goal', description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog='\n\n'.join(__doc__.split('\n\n')[1:]))
    for axis in 'xyz':
        ap.add_argument(axis, type=float, help=f'goal position {axis}, m')
    orientation = ap.add_mutually_exclusive_group(required=True)
    orientation.add_argument('--quat', nargs=4, type=float, metavar=('QX', 'QY', 'QZ', 'QW'),
                             help='orientation quaternion in geometry_msgs order')
    orientation.add_argument('--zxy', nargs=3, type=float, metavar=('A', 'B', 'C'),
                             help='orientation as intrinsic ZXY angles R = Rz(A) Rx(B) Ry(C), deg')
    ap.add_argument('--frame', default=BASE_FRAME, help='frame_id of the goal (default: %(default)s)')
    ap.add_argument('--topic', default='goal_pose', help='goal topic (default: %(default)s)')
    ap.add_argument('--status-topic', default='goal/status', help='status topic (default: %(default)s)')
    ap.add_argument('--wait', action='store_true', help='wait until the goal is reached or rejected')
    ap.add_argument('--timeout', type=float, default=60.0, help='wall time limit of every wait, s')
    args = ap.parse_args(argv)
    args.position = (args.x, args.y, args.z)
    if not all(math.isfinite(v) for v in args.position + tuple(args.quat or args.zxy)):
        ap.error('position and orientation must be finite numbers')
    if args.timeout <= 0:
        ap.error('--timeout must be > 0')
    return args


def make_goal(args):
    msg = PoseStamped()
    msg.header.frame_id = args.frame
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = args.position
    xyzw = args.quat if args.quat else quaternion.to_xyzw(euler.zxy_to_quaternion(np.radians(args.zxy)))
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = (float(v) for v in xyzw)
    return msg


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    try:
        own = rclpy.utilities.remove_ros_args(['send_goal'] + list(argv))[1:]
    except RuntimeError as e:          # rclpy's RCLInvalidROSArgsError
        print(f'usage: send_goal X Y Z (--quat QX QY QZ QW | --zxy A B C) [options]\n'
              f'send_goal: error: invalid ROS arguments: {rcl_reason(e)}', file=sys.stderr)
        return 2
    args = parse_args(own)
    rclpy.init(args=['send_goal'] + list(argv))
    node = rclpy.create_node('send_goal')
    statuses = []
    node.create_subscription(GoalStatus, args.status_topic, statuses.append, QoSProfile(depth=50))
    pub = node.create_publisher(PoseStamped, args.topic, 10)
    log = node.get_logger()
    code = 1
    try:
        deadline = time.monotonic() + args.timeout
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        if pub.get_subscription_count() == 0:
            log.error(f'no subscriber on {pub.topic_name} within {args.timeout} s: is the goal node running?')
            return 1
        if args.wait:
            # The current goal_id, so the answer to this goal can be told from earlier ones.
            t_status = time.monotonic() + min(2.0, args.timeout)
            while not statuses and time.monotonic() < t_status:
                rclpy.spin_once(node, timeout_sec=0.05)
            before = statuses[-1].goal_id if statuses else 0
            statuses.clear()
        pub.publish(make_goal(args))
        log.info(f'goal sent on {pub.topic_name} in {args.frame}')
        if not args.wait:
            # Give the reliable sample time to be delivered before the node goes away.
            end = time.monotonic() + 0.5
            while time.monotonic() < end:
                rclpy.spin_once(node, timeout_sec=0.05)
            code = 0
            return code
        while time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
            for s in statuses:
                if s.status == GoalStatus.STATUS_REJECTED and s.goal_id == before:
                    log.error(f'goal rejected: {s.reason}')
                    return 1
                if s.goal_id > before and s.status == GoalStatus.STATUS_REACHED:
                    log.info(f'goal {s.goal_id} reached: |e_p| = {s.position_error:.2e} m, '
                             f'theta~ = {math.degrees(s.orientation_error):.4f} deg')
                    code = 0
                    return code
            statuses.clear()
        log.error(f'goal not reached within {args.timeout} s')
        return 1
    except KeyboardInterrupt:
        return 1
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
