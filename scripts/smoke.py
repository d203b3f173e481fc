"""Smoke run: one vsd_msgs/EffortCommand goes round a real DDS topic (until the main job exists)."""
import time

import rclpy
from rclpy.experimental import EventsExecutor
from vsd_msgs.msg import EffortCommand

rclpy.init()
node = rclpy.create_node('smoke')
got = []
node.create_subscription(EffortCommand, 'effort_command', got.append, 10)
pub = node.create_publisher(EffortCommand, 'effort_command', 10)
ex = EventsExecutor()
ex.add_node(node)
msg = EffortCommand(name=[f'joint{i}' for i in range(1, 8)], effort=[0.0] * 7)
t0 = time.monotonic()
while not got and time.monotonic() - t0 < 10.0:
    pub.publish(msg)
    ex.spin_once(timeout_sec=0.05)
rclpy.try_shutdown()
if not got:
    raise SystemExit('smoke: no message came back within 10 s')
print(f'smoke: EffortCommand went round in {1e3 * (time.monotonic() - t0):.0f} ms')
