"""foxglove_view: the arm live in the Foxglove app, over a Foxglove WebSocket on localhost.

Serves a `foxglove-sdk` WebSocket server (default ws://127.0.0.1:8765, the app's default) and
forwards the vsd topics to it as they are on the wire: CDR bytes with their full `ros2msg`
definitions as schemas (the Foxglove app decodes ROS 2 messages itself), so its 3D panel draws
the arm from `/tf` + `/tf_static` + `/robot_description` (the URDF, a URDF layer with source
"topic") with the `setpoint` frame, and its plots read `/controller/state` (errors, energy) or
the small JSON channel `/vsd/errors` made here (|e_p| m, theta~ deg, E J: norms the plot panel
cannot compute). Layout: `config/foxglove_layout.json`.

Topics are picked up when a publisher appears (checked every `discovery_period` s), with the
publisher's QoS. Every message is logged with its sim-time stamp (header stamp, the first
transform's for TFMessage, else the latest `/clock`) and the server broadcasts sim time, so the
app's timeline is sim time. `/tf` and the latched topics go out whole; every other topic at most
`max_rate` messages per second of wall time (the 1 kHz topics would flood a browser). A client
that subscribes late gets the last message of each latched topic (`/tf_static`,
`/robot_description`, `setpoint`) at once, as a transient-local subscriber would.
"""
from __future__ import annotations

import math
import time

import foxglove
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy
from rclpy.serialization import deserialize_message

from vsd_ros.msgdefs import CLOCK, Definitions, UnknownTypeError
from vsd_ros import params, qos
from vsd_ros.interfaces import message_class
from vsd_ros.run import run_node

ERRORS_TOPIC = '/vsd/errors'
STATE_TYPE = 'vsd_msgs/msg/ControllerState'
UNLIMITED = ('/tf', '/tf_static', '/robot_description')   # never thinned by max_rate
TIME_PERIOD = 0.05    # s of wall time between two broadcasts of sim time to the app (20 Hz)
ERRORS_SCHEMA = {
    'type': 'object', 'title': 'vsd errors and energy (from controller/state)',
    'properties': {
        'position_error_m': {'type': 'number', 'description': '|x - x_d|, m'},
        'orientation_error_deg': {'type': 'number', 'description': 'theta~ = angle of R_d^T R, deg'},
        'energy_J': {'type': 'number', 'description': 'E of the corrected Eq. (28), J'},
        'saturated': {'type': 'boolean'},
    },
}

SPECS = [
    params.ParamSpec('host', '127.0.0.1', 'Address the WebSocket server binds to (127.0.0.1: this machine only).', read_only=True),
    params.ParamSpec('port', 8765, 'WebSocket port (8765: the Foxglove app\'s default; 0 = any free port, logged at start-up).', low=0, high=65535, read_only=True),
    params.ParamSpec('topics', '/tf /tf_static /robot_description /setpoint /controller/state /goal/status '
                     '/joint_states /sim/status /clock',
                     'Topics to forward, absolute names separated by spaces or commas; each is picked up once a publisher appears.',
                     read_only=True, check=lambda v: None if all(t.startswith('/') for t in topic_list(v)) and topic_list(v)
                     else 'give one or more absolute topic names (starting with /)'),
    params.ParamSpec('max_rate', 30.0, 'Most messages per second (wall) forwarded per topic, except /tf, /tf_static and /robot_description (0 = all).', low=0.0, high=10000.0),
    params.ParamSpec('discovery_period', 0.5, 'Wall time between two looks for new publishers, s.', low=0.01, high=60.0, read_only=True),
]


def topic_list(text):
    """The topic names of the `topics` parameter (spaces or commas between them)."""
    return [t for t in text.replace(',', ' ').split() if t]


class _Listener(foxglove.ServerListener):
    """Re-sends the last message of a latched topic when a client subscribes to it."""

    def __init__(self, view):
        super().__init__()
        self._view = view

    def on_subscribe(self, client, channel):
        latched = self._view.latched.get(channel.id)
        if latched is not None:
            fox_channel, data, log_time = latched
            fox_channel.log(data, log_time=log_time)


class FoxgloveView(Node):
    """The forwarding node; ``**kwargs`` go to rclpy's Node (context, parameter_overrides, ...)."""

    node_name = 'foxglove_view'

    def __init__(self, **kwargs):
        super().__init__(self.node_name, **kwargs)
        self.p = params.declare(self, SPECS)
        self.param_specs = SPECS   # main() warns of parameters given but not in it
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.definitions = Definitions()
        self.latched = {}            # foxglove channel id -> (channel, last data, log time)
        self.counts = {}             # topic -> messages forwarded
        self._channels = {}          # topic -> foxglove Channel
        self._subs = {}
        self._skipped = set()
        self._last_sent = {}         # topic -> wall time of the last forwarded message
        self._clock_ns = None
        self._last_time_broadcast = 0.0
        self._broadcast_ns = None    # the sim time the app was last told
        self._fox = foxglove.Context()   # private: several views in one process stay apart
        self.server = foxglove.start_server(
            name='vsd', host=self.p['host'], port=self.p['port'], context=self._fox,
            capabilities=[foxglove.Capability.Time], supported_encodings=['cdr', 'json'],
            server_listener=_Listener(self))
        self.port = self.server.port
        self._errors = foxglove.Channel(ERRORS_TOPIC, schema=ERRORS_SCHEMA, context=self._fox)
        self.create_timer(self.p['discovery_period'], self.discover,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        # The newest sim time a throttled /clock held back, once the clock stops (a pause, the
        # end of a run): the app's clock ends where the sim is, not up to 50 ms of wall before.
        self.create_timer(TIME_PERIOD, self._flush_time, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.discover()
        self.get_logger().info(f"Foxglove WebSocket server on ws://{self.p['host']}:{self.port} "
                               '(Foxglove app: Open connection; layout: config/foxglove_layout.json)')

    # -- discovery --------------------------------------------------------------------------
    def discover(self):
        wanted = set(topic_list(self.p['topics']))
        for topic, types in self.get_topic_names_and_types():
            if topic not in wanted or topic in self._subs or topic in self._skipped:
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if publishers:
                self._subscribe(topic, types[0], publishers)

    def _subscribe(self, topic, msgtype, publishers):
        try:
            cls = message_class(msgtype)
            text, _ = self.definitions.definition(msgtype)
            stamp_at = None if msgtype == CLOCK else self.definitions.stamp_offset(msgtype)
        except (ImportError, AttributeError, ValueError, UnknownTypeError) as exc:
            self._skipped.add(topic)
            self.get_logger().warning(f'not forwarding {topic} ({msgtype}): {exc}')
            return
        channel = foxglove.Channel(topic, message_encoding='cdr', context=self._fox, schema=foxglove.Schema(
            name=msgtype, encoding='ros2msg', data=text.encode()))
        # Depth 10: the newest first, no backlog (a latched topic keeps one sample per publisher).
        profile = qos.adapted([p.qos_profile for p in publishers], depth=10)
        latched = profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
        self._channels[topic] = channel
        self.counts[topic] = 0
        callback = self._make_callback(topic, channel, stamp_at, msgtype, latched)
        self._subs[topic] = self.create_subscription(cls, topic, callback, profile, raw=True)
        self.get_logger().info(f'forwarding {topic} [{msgtype}]')

    def _make_callback(self, topic, channel, stamp_at, msgtype, latched):
        limited = topic not in UNLIMITED and not latched
        is_clock, is_state = msgtype == CLOCK, msgtype == STATE_TYPE

        def on_message(data):
            now = time.monotonic()
            if is_clock:
                self._on_clock(data, now)
            rate = self.p['max_rate']
            if limited and rate > 0.0 and now - self._last_sent.get(topic, -math.inf) < 1.0 / rate:
                return
            self._last_sent[topic] = now
            log_time = self._clock_ns
            if stamp_at is not None and len(data) >= stamp_at + 8:
                sec = int.from_bytes(data[stamp_at:stamp_at + 4], 'little', signed=True)
                nsec = int.from_bytes(data[stamp_at + 4:stamp_at + 8], 'little')
                log_time = sec * 1_000_000_000 + nsec
            data = bytes(data)
            channel.log(data, log_time=log_time)
            self.counts[topic] += 1
            if latched:
                self.latched[channel.id()] = (channel, data, log_time)
            if is_state:
                self._log_errors(data, log_time)
        return on_message

    def _on_clock(self, data, now):
        sec = int.from_bytes(data[4:8], 'little', signed=True)
        self._clock_ns = sec * 1_000_000_000 + int.from_bytes(data[8:12], 'little')
        if now - self._last_time_broadcast >= TIME_PERIOD:      # the app's clock: sim time, 20 Hz
            self._broadcast_time(now)

    def _broadcast_time(self, now):
        self._last_time_broadcast, self._broadcast_ns = now, self._clock_ns
        self.server.broadcast_time(self._clock_ns)

    def _flush_time(self):
        now = time.monotonic()
        if (self._clock_ns is not None and self._clock_ns != self._broadcast_ns
                and now - self._last_time_broadcast >= TIME_PERIOD):
            self._broadcast_time(now)

    def _log_errors(self, data, log_time):
        from vsd_msgs.msg import ControllerState
        s = deserialize_message(data, ControllerState)
        e = s.e_p
        self._errors.log({'position_error_m': math.sqrt(e.x * e.x + e.y * e.y + e.z * e.z),
                          'orientation_error_deg': math.degrees(s.orientation_error_angle),
                          'energy_J': s.energy, 'saturated': bool(s.saturated)}, log_time=log_time)
        self.counts[ERRORS_TOPIC] = self.counts.get(ERRORS_TOPIC, 0) + 1

    def _on_set_parameters(self, changes):
        from rcl_interfaces.msg import SetParametersResult
        new, reason = params.update(SPECS, self.p, changes)
        if new is None:
            self.get_logger().warning(f'parameter change rejected: {reason}')
            return SetParametersResult(successful=False, reason=reason)
        self.p = new
        return SetParametersResult(successful=True)

    def destroy_node(self):
        self.server.stop()
        return super().destroy_node()


def main(args=None):
    return run_node(FoxgloveView, args)


if __name__ == '__main__':
    raise SystemExit(main())
