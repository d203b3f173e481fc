"""The `main()` of a vsd node: init, construct (bad parameters -> clear error, exit 2), spin.

rclpy 7.1.6's EventsExecutor.spin() busy-waits without running callbacks in these wheels
(observed here); spin_once() in a loop works, so that is the main loop.
"""
import rclpy
from rclpy.executors import ExternalShutdownException


def spin_forever(executor, context=None):
    """Run `executor` until the context shuts down (SIGINT/SIGTERM) or Ctrl-C."""
    try:
        while rclpy.ok(context=context):
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass


def run_node(node_class, name, args=None):
    """Construct `node_class()` after rclpy.init(args), spin it on an EventsExecutor."""
    from rclpy.experimental import EventsExecutor
    rclpy.init(args=args)
    try:
        node = node_class()
    except (ValueError, RuntimeError, rclpy.exceptions.ParameterException) as e:
        rclpy.logging.get_logger(name).fatal(f'cannot start: {e}')
        rclpy.try_shutdown()
        return 2
    executor = EventsExecutor()
    executor.add_node(node)
    spin_forever(executor)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0
