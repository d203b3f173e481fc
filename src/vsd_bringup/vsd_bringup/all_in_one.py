"""all_in_one: sim, controller and goal nodes in one process on one executor.

The fastest way to run the system (no inter-process hops in lockstep). ROS arguments apply to
every node, keyed by node name in the parameter files, e.g.
  all_in_one --ros-args --params-file config/vsd.yaml --params-file config/fig2.yaml
Options before --ros-args: --executor events|single (default events).
"""
import argparse
import sys

import rclpy

from vsd_bringup.system import EXECUTORS, System
from vsd_controller.spin import spin_forever


def main(argv=None):
    argv = sys.argv if argv is None else argv
    ap = argparse.ArgumentParser(prog='all_in_one', description=__doc__.split('\n\n')[0])
    ap.add_argument('--executor', choices=EXECUTORS, default='events')
    args = ap.parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
    rclpy.init(args=argv)
    try:
        system = System(context=rclpy.get_default_context(), executor=args.executor)
    except (ValueError, RuntimeError, rclpy.exceptions.ParameterException) as e:
        rclpy.logging.get_logger('all_in_one').fatal(str(e))
        rclpy.try_shutdown()
        return 2
    spin_forever(system.executor)
    system.close()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
