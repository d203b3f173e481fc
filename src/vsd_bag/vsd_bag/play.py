"""``play``: republish a bag on its topics with the recorded timing.

Messages go out as the serialized bytes stored in the bag, in log-time order, at wall time
``t0 + (log_time - first log time) / rate``, each topic with the reliability, durability and
depth its publishers offered when it was recorded (``setpoint`` stays transient local).
``--clock`` publishes ``/clock`` from the bag's log times (instead of any recorded
``/clock``), so nodes with ``use_sim_time`` follow the replay. A replayed topic that another
node publishes too (a replay beside the running nodes) is warned about, naming the topic and
its publishers: replay on another ``ROS_DOMAIN_ID`` or with ``--topics`` / remapping.

Usage::

    play BAG [--rate R] [--loop] [--topics T ...] [--clock [HZ]]
"""

import argparse
import sys
import time

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg

from vsd_bag.reader import BagError, BagReader
from vsd_ros import qos
from vsd_ros.interfaces import message_class
from vsd_ros.run import parse_node_args, run

TICK = 0.001        # s (wall) between publishing rounds
MAX_PER_TICK = 50   # messages per round at most, so subscribers in the same executor keep up
LIVE_CHECK_PERIOD = 0.5   # s (wall) between two looks for live publishers of the replayed topics


def publisher_qos(profiles):
    """Publisher QoS from the recorded offered profiles (rosbag2 v9 dicts)."""
    if not profiles:
        return qos.DATA
    reliable = all(str(p.get('reliability')).lower() in ('reliable', '1') for p in profiles)
    latched = any(str(p.get('durability')).lower() in ('transient_local', '1') for p in profiles)
    depth = max([int(p.get('depth') or 0) for p in profiles] + [100])
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


class Player(Node):
    """Replays ``bag`` (path); ``**kwargs`` go to Node (``context=``, ...).

    ``rate``: replay speed factor (> 0); ``loop``: start over at the end; ``topics``: names
    to replay (all if None); ``clock``: publish ``/clock`` at ``clock_hz`` (wall) from the
    bag's log times.
    """

    def __init__(self, bag, rate=1.0, loop=False, topics=None, clock=False, clock_hz=100.0,
                 node_name='player', **kwargs):
        super().__init__(node_name, **kwargs)
        if not rate > 0.0:
            raise ValueError(f'rate must be > 0, not {rate}')
        self.rate, self.loop, self.clock = rate, loop, clock
        self.done = False
        self.error = None
        self._clock_period = 1.0 / clock_hz
        self.reader = BagReader(bag)
        try:
            self._open(topics, clock)
            self._start()
        except BaseException:   # a missing topic, an unknown type, a corrupt first chunk
            self.reader.close()
            raise
        self.published = {name: 0 for name in self.topics}
        self.live = {}          # topic -> the other nodes publishing it (warned once each)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(TICK, self._tick, clock=steady)
        self.create_timer(LIVE_CHECK_PERIOD, self.check_live, clock=steady)
        self.check_live()

    def check_live(self):
        """Warn, once per topic, about the replayed topics that other nodes publish too: a
        replay beside running nodes feeds them the recorded messages as if live (the goal
        node takes replayed goals, the sim replayed commands). Discovery takes a moment, so
        this runs every LIVE_CHECK_PERIOD s; returns ``live``."""
        me = (self.get_name(), self.get_namespace())
        for topic in [*self.topics, *(['/clock'] if self.clock else [])]:
            if topic in self.live:
                continue
            others = sorted({f"{i.node_namespace.rstrip('/')}/{i.node_name}"
                             for i in self.get_publishers_info_by_topic(topic)
                             if (i.node_name, i.node_namespace) != me})
            if others:
                self.live[topic] = others
                self.get_logger().warning(
                    f"{topic} already has live publishers ({', '.join(others)}): its subscribers "
                    f"get the replayed messages too; replay on another ROS_DOMAIN_ID, with "
                    f"--topics, or remap (-r {topic}:=/replay{topic}) to keep them apart")
        return self.live

    def _open(self, topics, clock):
        """Check the topics to replay and create their publishers (and /clock's)."""
        names = list(self.reader.topics) if topics is None else [
            t if t.startswith('/') else f'/{t}' for t in topics]
        missing = [t for t in names if t not in self.reader.topics]
        if missing:
            raise BagError(f'{self.reader.mcap_path}: no topic {", ".join(missing)} in the bag')
        if clock:
            names = [t for t in names if t != '/clock']
            self._clock_pub = self.create_publisher(ClockMsg, '/clock', 10)
        self._pubs = {}
        for name in names:
            t = self.reader.require(name)
            self._pubs[name] = self.create_publisher(message_class(t.type), name,
                                                     publisher_qos(t.qos))
        self.topics = names

    def _start(self):
        self._messages = self.reader.messages(self.topics)
        self._next = next(self._messages, None)
        self._t0_log = self._next[1] if self._next else 0
        self._t0_wall = time.monotonic()
        self._last_clock = -1.0

    def bag_time(self):
        """Bag log time (ns) the replay has reached now."""
        return self._t0_log + int((time.monotonic() - self._t0_wall) * self.rate * 1e9)

    def _tick(self):
        try:
            self._play_due()
        except BagError as exc:   # e.g. a corrupt chunk met mid-replay: stop; main() reports it
            self.error, self.done = exc, True
            rclpy.try_shutdown(context=self.context)

    def _play_due(self):
        if self.done:
            return
        now = self.bag_time()
        sent = 0
        while self._next is not None and self._next[1] <= now and sent < MAX_PER_TICK:
            topic, log_time, data = self._next
            self._pubs[topic].publish(data)
            self.published[topic] += 1
            sent += 1
            self._next = next(self._messages, None)
        if self.clock and time.monotonic() - self._last_clock >= self._clock_period:
            self._last_clock = time.monotonic()
            msg = ClockMsg()
            msg.clock.sec, msg.clock.nanosec = divmod(now, 1_000_000_000)
            self._clock_pub.publish(msg)
        if self._next is None:
            if self.loop:
                self._start()
            else:
                self.done = True
                self.get_logger().info(f'played {sum(self.published.values())} messages')

    def destroy_node(self):
        self.reader.close()
        super().destroy_node()


def _parser():
    p = argparse.ArgumentParser(prog='play',
                                description='Republish a bag with its recorded timing.')
    p.add_argument('bag', help='bag directory or .mcap file')
    p.add_argument('--rate', type=float, default=1.0, help='speed factor (default 1)')
    p.add_argument('--loop', action='store_true', help='start over at the end')
    p.add_argument('--topics', nargs='+', metavar='TOPIC', help='replay only these topics')
    p.add_argument('--clock', nargs='?', type=float, const=100.0, default=None, metavar='HZ',
                   help='publish /clock from the bag time at HZ (default 100 Hz)')
    return p


def main(args=None):
    """The `play` executable; `args`: the arguments after the program name (default
    sys.argv[1:]). Exits when the bag has been played (0), on Ctrl-C (0), or when it cannot be
    read (1, with the reason)."""
    argv = list(sys.argv if args is None else ['play', *args])
    parser = _parser()
    opts = parse_node_args(parser, argv)
    if not opts.rate > 0.0:
        parser.error('--rate must be > 0')
    if opts.clock is not None and not opts.clock > 0.0:
        parser.error('--clock HZ must be > 0')
    return run(_player, 'player', argv, opts=opts, failures=(BagError,))


def _player(opts):
    player = Player(opts.bag, rate=opts.rate, loop=opts.loop, topics=opts.topics,
                    clock=opts.clock is not None, clock_hz=opts.clock or 100.0)
    finished = []

    def stop_when_done():
        # Linger 0.5 s after the last message so reliable subscribers get the tail.
        if player.done:
            finished.append(time.monotonic())
            if finished[-1] - finished[0] >= 0.5:
                rclpy.try_shutdown(context=player.context)
    player.create_timer(0.1, stop_when_done, clock=Clock(clock_type=ClockType.STEADY_TIME))
    return player


if __name__ == '__main__':
    sys.exit(main())
