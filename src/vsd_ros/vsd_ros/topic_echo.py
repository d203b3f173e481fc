"""``echo``: print the messages of a topic as YAML, as ``ros2 topic echo`` does on a stock
install (the PyPI wheels have no ``ros2`` command line).

    vsd-run vsd_ros echo sim/status               # every message, until Ctrl-C
    vsd-run vsd_ros echo goal/status --once       # the first one, then exit

The type comes from the topic's publishers (waited for up to ``--timeout`` s, like ``ros2
topic echo`` waits for one); the subscription takes the reliability and durability they offer,
so a transient-local topic (``setpoint``, ``robot_description``) gives its last message.
Relative names are resolved in the root namespace. Exit status 0 after the messages asked
for (or Ctrl-C), 1 when no publisher or no message came within ``--timeout``, 2 for bad
arguments.
"""
import argparse
import sys
import time

from vsd_ros import qos
from vsd_ros.interfaces import message_class
from vsd_ros.run import absolute, parse_node_args, session, tool_node

DEPTH = 100


def to_plain(msg):
    """A ROS message as plain Python (dicts in field order, lists, numbers, strings)."""
    if hasattr(msg, 'get_fields_and_field_types'):
        return {name: to_plain(getattr(msg, name)) for name in msg.get_fields_and_field_types()}
    if isinstance(msg, (bytes, bytearray)):
        return list(msg)
    if isinstance(msg, (list, tuple)) or hasattr(msg, 'tolist'):
        return [to_plain(v) for v in (msg.tolist() if hasattr(msg, 'tolist') else msg)]
    return msg


def to_yaml(msg):
    """The message as the block YAML ``ros2 topic echo`` prints (without the ``---``)."""
    import yaml
    return yaml.safe_dump(to_plain(msg), sort_keys=False, default_flow_style=False).rstrip('\n')


def _parser():
    p = argparse.ArgumentParser(prog='echo', description=__doc__.split('\n\n')[0])
    p.add_argument('topic', help='topic name, e.g. sim/status (relative = in the root namespace)')
    p.add_argument('--once', action='store_true', help='print one message and exit')
    p.add_argument('--count', type=int, metavar='N', help='print N messages and exit')
    p.add_argument('--timeout', type=float, default=10.0, metavar='S',
                   help='give up (exit 1) when no publisher or no message comes within S s of wall '
                        'time (default 10; 0 = wait for ever)')
    return p


def main(args=None):
    argv = list(sys.argv if args is None else ['echo', *args])
    parser = _parser()
    opts = parse_node_args(parser, argv)
    count = 1 if opts.once else opts.count
    if count is not None and count < 1:
        parser.error('--count must be >= 1')
    if opts.timeout < 0:
        parser.error('--timeout must be >= 0')
    topic = absolute(opts.topic)
    import rclpy
    with session(argv) as stop:
        node, executor = tool_node('echo')
        deadline = time.monotonic() + opts.timeout if opts.timeout > 0 else float('inf')
        printed = []

        def expired():
            return stop or not rclpy.ok() or time.monotonic() > deadline
        publishers = []
        while not publishers and not expired():
            publishers = node.get_publishers_info_by_topic(topic)
            if not publishers:
                executor.spin_once(timeout_sec=0.05)
        if not publishers:
            if not stop:
                print(f'echo: no publisher of {topic} within {opts.timeout:g} s', file=sys.stderr)
            node.destroy_node()
            return 0 if stop else 1
        cls = message_class(publishers[0].topic_type)

        def on_message(msg):
            if count is None or len(printed) < count:
                print(to_yaml(msg) + '\n---', flush=True)
                printed.append(True)
        node.create_subscription(cls, topic, on_message,
                                 qos.adapted([p.qos_profile for p in publishers], DEPTH))
        while (count is None or len(printed) < count) and not (stop or not rclpy.ok()):
            if not printed and time.monotonic() > deadline:
                print(f'echo: no message on {topic} within {opts.timeout:g} s', file=sys.stderr)
                node.destroy_node()
                return 1
            executor.spin_once(timeout_sec=0.05)
        node.destroy_node()
    return 0


if __name__ == '__main__':
    sys.exit(main())
