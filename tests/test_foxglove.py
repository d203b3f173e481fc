"""The live Foxglove view: a real WebSocket client speaking the Foxglove protocol (subprotocol
foxglove.sdk.v1: serverInfo, advertise, subscribe, binary messageData) receives the forwarded
topics, decodes them with the schemas the server advertised, and finds the arm where FK of the
description says; latched topics reach a late client; max_rate thins the 1 kHz topics; the
layout file is current and names topics the view serves.
"""
import asyncio
import json
import struct
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy

from vsd_core import arm, quaternion, urdf
from harness import scaled

REPO = Path(__file__).resolve().parents[1]
FIG2 = [REPO / 'config' / 'vsd.yaml', REPO / 'config' / 'fig2.yaml']
SUBPROTOCOL = 'foxglove.sdk.v1'
MESSAGE_DATA = 0x01              # binary opcodes of the Foxglove protocol: messageData,
TIME = 0x02                      # and the server's time (Capability.Time)


class Client:
    """A Foxglove WebSocket client in its own thread: subscribes to every advertised channel
    (also ones advertised later) and keeps every message: (channel, log time ns, payload)."""

    def __init__(self, port, deadline_s=60.0):
        self.port, self.deadline_s = port, deadline_s
        self.channels, self.messages, self.server_info, self.times = {}, [], None, []
        self.subscribed = threading.Event()
        self.stop = threading.Event()
        self.error = None
        self._thread = threading.Thread(target=lambda: asyncio.run(self._main()), daemon=True)
        self._thread.start()

    async def _main(self):
        import websockets
        try:
            async with websockets.connect(f'ws://127.0.0.1:{self.port}', subprotocols=[SUBPROTOCOL],
                                          max_size=None) as ws:
                assert ws.subprotocol == SUBPROTOCOL
                sub_of, next_id = {}, 1
                end = time.monotonic() + self.deadline_s
                while not self.stop.is_set() and time.monotonic() < end:
                    try:
                        frame = await asyncio.wait_for(ws.recv(), 0.1)
                    except asyncio.TimeoutError:
                        continue
                    if isinstance(frame, bytes) and frame[0] == TIME:
                        self.times.append(struct.unpack_from('<Q', frame, 1)[0])
                        continue
                    if isinstance(frame, bytes):
                        assert frame[0] == MESSAGE_DATA, frame[0]
                        sub, log_time = struct.unpack_from('<IQ', frame, 1)
                        self.messages.append((sub_of[sub], log_time, frame[13:]))
                        continue
                    msg = json.loads(frame)
                    if msg['op'] == 'serverInfo':
                        self.server_info = msg
                    elif msg['op'] == 'advertise':
                        subs = []
                        for ch in msg['channels']:
                            self.channels[ch['id']] = ch
                            sub_of[next_id] = ch
                            subs.append({'id': next_id, 'channelId': ch['id']})
                            next_id += 1
                        await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': subs}))
                        self.subscribed.set()
        except Exception as exc:   # reported by the test, not lost in the thread
            self.error = exc

    def close(self):
        self.stop.set()
        self._thread.join(timeout=scaled(10))
        assert not self._thread.is_alive()

    def decoded(self, topic):
        """[(log time, message)] of ``topic`` decoded with the schema the server advertised."""
        from vsd_bag.schemas import typestore_from_schemas
        out = []
        for ch, log_time, payload in self.messages:
            if ch['topic'] != topic:
                continue
            if ch['encoding'] == 'json':
                out.append((log_time, json.loads(payload)))
                continue
            assert ch['encoding'] == 'cdr' and ch['schemaEncoding'] == 'ros2msg'
            store = typestore_from_schemas({ch['schemaName']: ch['schema']})
            out.append((log_time, store.deserialize_cdr(payload, ch['schemaName'])))
        return out


@pytest.fixture(scope='module')
def served():
    """Fig. 2 for 0.6 s through the nodes with foxglove_view (port 0), a client connected
    before the run, one connected after it, and the joint states seen on the ROS side."""
    from sensor_msgs.msg import JointState
    from vsd_bringup.system import System
    from vsd_viz.foxglove_view import FoxgloveView
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    system = view = early = late = None
    states = []
    try:
        view = FoxgloveView(context=ctx, parameter_overrides=[Parameter('port', value=0)])
        system = System(param_files=FIG2, context=ctx, extra_nodes=[view],
                        overrides={'sim': [Parameter('start_paused', value=True)]})
        probe = rclpy.create_node('js_probe', context=ctx)
        probe.create_subscription(JointState, 'joint_states', states.append,
                                  QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE))
        system.add_node(probe)
        assert system.spin_until(lambda: {'/tf', '/tf_static', '/robot_description', '/controller/state'}
                                 <= set(view.counts), 20.0), view.counts
        early = Client(view.port)
        assert system.spin_until(lambda: early.subscribed.is_set() or early.error, scaled(20.0))
        system.spin_until(lambda: False, scaled(0.3))      # the subscriptions reach the server
        states.clear()
        system.sim.set_paused(False)
        t0 = time.monotonic()
        system.run_until(0.6, timeout=scaled(120.0))
        system.sim.set_paused(True)
        wall = time.monotonic() - t0
        system.spin_until(lambda: False, scaled(0.5))      # the last messages go out
        early.close()
        late = Client(view.port)
        assert system.spin_until(lambda: late.subscribed.is_set() or late.error, scaled(20.0))
        system.spin_until(lambda: False, scaled(0.5))
        late.close()
        counts = dict(view.counts)
    finally:
        if system is not None:
            system.close()
        elif view is not None:
            view.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert early.error is None and late.error is None, (early.error, late.error)
    return early, late, states, counts, wall, view.port


def _tr(msg):
    out = []
    for tr in msg.transforms:
        t, r = tr.transform.translation, tr.transform.rotation
        T = np.eye(4)
        T[:3, :3] = quaternion.to_matrix(quaternion.from_xyzw((r.x, r.y, r.z, r.w)))
        T[:3, 3] = (t.x, t.y, t.z)
        out.append((tr.header.frame_id, tr.child_frame_id, T,
                    tr.header.stamp.sec * 10**9 + tr.header.stamp.nanosec))
    return out


def test_client_gets_server_info_and_the_advertised_schemas(served):
    early, *_ = served
    assert early.server_info['name'] == 'vsd' and 'time' in early.server_info['capabilities']
    by_topic = {ch['topic']: ch for ch in early.channels.values()}
    assert {'/tf', '/tf_static', '/robot_description', '/setpoint', '/controller/state',
            '/vsd/errors'} <= set(by_topic)
    assert by_topic['/tf']['schemaName'] == 'tf2_msgs/msg/TFMessage'
    assert 'MSG: geometry_msgs/TransformStamped' in by_topic['/tf']['schema']
    assert by_topic['/robot_description']['schemaName'] == 'std_msgs/msg/String'
    assert by_topic['/vsd/errors']['encoding'] == 'json'
    # The server's clock is sim time (the run covers 0 to 0.6 s of it) and ends where the sim
    # stopped, however fast the run went (the last /clock a 20 Hz throttle held back goes out)
    assert early.times and all(0 <= t <= 2 * 10**9 for t in early.times) and max(early.times) == 6 * 10**8


def test_the_arm_reaches_the_client_where_fk_says(served):
    """Every /tf of the sim the client decoded composes (with /tf_static) to FK of the
    robot_description it received at the joint state of the same sim time, to 1e-9."""
    early, _, states, *_ = served
    (_, description), = early.decoded('/robot_description')
    assert description.data == urdf.installed_urdf_path().read_text()
    chain = urdf.Chain(description.data, base=urdf.WORLD_FRAME)
    static = [tr for _, m in early.decoded('/tf_static') for tr in _tr(m)]
    q_at = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec: np.array(m.position) for m in states}
    sim_tf = [(t, m) for t, m in early.decoded('/tf') if m.transforms[0].child_frame_id != 'setpoint']
    assert len(sim_tf) >= 25                                  # 0.6 s at tf_period 0.02 s
    for log_time, msg in sim_tf:
        moving = _tr(msg)
        assert log_time == moving[0][3]                         # log time = sim time
        frames = {urdf.WORLD_FRAME: np.eye(4)}
        for parent, child, T, _ in static[:1] + moving + static[1:]:
            frames[child] = frames[parent] @ T
        expected = chain.frames(q_at[log_time])
        for link in ['base_link', *arm.LINK_NAMES, arm.EE_LINK]:
            np.testing.assert_allclose(frames[link], expected[link], atol=1e-9, err_msg=link)
    setpoints = [m for _, m in early.decoded('/tf') if m.transforms[0].child_frame_id == 'setpoint']
    assert len(setpoints) >= 25
    (_, sp), = early.decoded('/setpoint')
    np.testing.assert_allclose(_tr(setpoints[-1])[0][2][:3, 3],
                               (sp.pose.position.x, sp.pose.position.y, sp.pose.position.z), atol=0)


def test_errors_and_energy_reach_the_client(served):
    early, _, _, counts, wall, _ = served
    states = dict(early.decoded('/controller/state'))
    errors = early.decoded('/vsd/errors')
    assert errors and len(errors) == len(states)
    for log_time, e in errors:
        s = states[log_time]
        ep = np.array([s.e_p.x, s.e_p.y, s.e_p.z])
        assert e['position_error_m'] == pytest.approx(np.linalg.norm(ep), rel=1e-12)
        assert e['orientation_error_deg'] == pytest.approx(np.degrees(s.orientation_error_angle), rel=1e-12)
        assert e['energy_J'] == s.energy
    # The Fig. 2 move: the errors fall while the client watches.
    assert errors[-1][1]['position_error_m'] < 0.5 * errors[0][1]['position_error_m']
    # max_rate (30/s wall) thins the 1 kHz controller/state; /tf goes whole.
    assert len(states) <= 30 * (wall + 1.5)
    assert counts['/controller/state'] <= 30 * (wall + 3.0)


def test_a_late_client_gets_the_latched_topics(served):
    _, late, *_ = served
    topics = [ch['topic'] for ch, _, _ in late.messages]
    for latched in ('/tf_static', '/robot_description', '/setpoint'):
        assert latched in topics, topics
    assert '/tf' not in topics          # the sim is paused: nothing new, and /tf is not latched


def test_layout_is_current_and_uses_served_topics():
    from vsd_viz import layout
    path = REPO / 'config' / 'foxglove_layout.json'
    assert path.read_text() == layout.layout_json(), \
        'regenerate: scripts/with-env.sh python -m vsd_viz.layout > config/foxglove_layout.json'
    text = path.read_text()
    doc = json.loads(text)
    panels = []

    def walk(node):
        if node.get('type') == 'panel':
            panels.append(node)
        for item in node.get('items', []):
            walk(item['content'])
    walk(doc['content'])
    assert sorted(p['panelType'] for p in panels) == ['Plot', 'Plot', 'RawMessages', 'ThreeDee']
    urdf_layer, = [v for p in panels if p['panelType'] == 'ThreeDee' for v in p['config']['layers'].values()
                   if v['layerId'] == 'foxglove.Urdf']
    assert urdf_layer['sourceType'] == 'topic' and urdf_layer['topic'] == '/robot_description'
    for topic in ('/robot_description', '/vsd/errors', '/controller/state'):
        assert topic in text


def test_port_in_use_is_one_clear_error(served, tmp_path):
    """A second view on a port that is taken: FATAL naming it, exit 2."""
    import socket
    import subprocess
    sock = socket.socket()
    sock.bind(('127.0.0.1', 0))
    sock.listen(1)
    port = sock.getsockname()[1]
    try:
        exe = REPO / 'ros2_ws' / 'install' / 'vsd_viz' / 'lib' / 'vsd_viz' / 'foxglove_view'
        res = subprocess.run([exe, '--ros-args', '-p', f'port:={port}'], capture_output=True,
                             text=True, timeout=scaled(60))
    finally:
        sock.close()
    assert res.returncode == 2, res.stderr
    assert 'cannot start' in res.stderr and 'Traceback' not in res.stderr
