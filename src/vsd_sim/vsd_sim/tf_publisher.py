"""TF and robot description of the sim: `/tf`, `/tf_static`, `robot_description`.

The sim node calls :meth:`ArmTfPublisher.publish` with every state it publishes; every
`tf_period` of sim time it sends the transforms of the arm's joints on `/tf` (stamp = the
state's sim time), so RViz and Foxglove draw the arm from the sim alone. At start-up it sends
the fixed transforms (`world` -> `base_link`, `link7` -> `ee_link`; an arm from a robot
description: `world` -> its base link, its fixed links, the tip -> `ee_link`) on `/tf_static`
and the URDF of the arm it simulates on `robot_description` (the paper's generated one, or the
URDF the sim was given; none for MJCF) (both reliable + transient local, as tf2's static
broadcaster and robot_state_publisher do). Frames and URDF: :mod:`vsd_core.frames`,
:mod:`vsd_core.urdf` (the same names as the installed `share/vsd_core/urdf/vsd_arm.urdf`, so
robot_state_publisher fed with `joint_states` gives the same TF).

`/tf` goes as CDR bytes built by `vsd_ros.wire` (one `struct.pack`, no message objects), so the
1 kHz loop pays only every `tf_period`.
"""
from __future__ import annotations

import math

from std_msgs.msg import String
from tf2_msgs.msg import TFMessage
from geometry_msgs.msg import TransformStamped

from vsd_core import quaternion, urdf
from vsd_core.frames import ArmFrames
from vsd_ros import params, qos, wire


def _pose_check(v):
    return None if not v or math.hypot(*v[3:]) > 1e-9 else 'its quaternion qx, qy, qz, qw is zero'


def world_to_base(value, node_arm):
    """The pose of the base in world (x, y, z, qx, qy, qz, qw): the parameter's `value`, else
    (empty) the description's fixed root joint, else identity."""
    if value:
        return tuple(value)
    return node_arm.world_to_base or (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)


SPECS = [
    params.ParamSpec('tf_period', 0.02, 'Sim time between two /tf messages with the transforms of every joint of the arm, s (0 = no /tf). /tf_static and robot_description are published once at start-up either way.', low=0.0, high=1.0),
    params.ParamSpec('world_to_base', [], "Pose of the base in world on /tf_static and in the paper's arm's robot_description: x, y, z (m), qx, qy, qz, qw (keep it equal to the goal node's world_to_base). Empty = the description's fixed joint to world where it has one, else identity.", length=(0, 7), read_only=True, check=_pose_check),
]


def transform_msg(parent, child, ns, t, xi):
    """geometry_msgs/TransformStamped of ``child`` in ``parent``: ``t`` (3,) m, ``xi`` [w, x, y, z]."""
    m = TransformStamped()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    m.header.frame_id, m.child_frame_id = parent, child
    m.transform.translation.x, m.transform.translation.y, m.transform.translation.z = (float(v) for v in t)
    r = m.transform.rotation
    r.x, r.y, r.z, r.w = (float(v) for v in quaternion.to_xyzw(xi))
    return m


class ArmTfPublisher:
    """`/tf` every `tf_period` (read from ``node.p``, so a runtime change applies), `/tf_static`
    and `robot_description` once. ``node_arm``: the sim's `vsd_core.description.NodeArm`
    (robot_description: the URDF it was given, or the one generated for the paper's arm; none
    for an MJCF description, which robot_state_publisher cannot read)."""

    def __init__(self, node, node_arm, start_ns=0):
        self._node = node
        pose = world_to_base(node.p['world_to_base'], node_arm)
        self.frames = ArmFrames(node_arm.model, pose, node_arm.base_link)
        self._encode = wire.TFMessageEncoder(self.frames.moving_names).encode
        self._tf_pub = node.create_publisher(TFMessage, '/tf', qos.TF)
        self._static_pub = node.create_publisher(TFMessage, '/tf_static', qos.LATCHED)
        self._description_pub = node.create_publisher(String, 'robot_description', qos.LATCHED)
        self.description = (urdf.to_urdf(node_arm.desc, world_to_base=pose) if node_arm.desc is not None
                            else node_arm.urdf)
        self._static_pub.publish(TFMessage(transforms=[
            transform_msg(p, c, start_ns, t, xi) for p, c, t, xi in self.frames.fixed]))
        if self.description is not None:
            self._description_pub.publish(String(data=self.description))
        self._next_ns = start_ns
        self.published = 0

    def publish(self, ns, qpos, again=False):
        """Send `/tf` for the state ``qpos`` stamped ``ns`` (integer ns) if `tf_period` is due,
        or with ``again`` (the state published again: the start state while the sim waits for
        a controller, a resumed or reset one), so a viewer that joins then draws the arm at once."""
        period = self._node.p['tf_period']
        if (ns < self._next_ns and not again) or period <= 0.0:
            return
        self._next_ns = ns + round(period * 1e9)
        t, xi = self.frames.moving(qpos)
        self._tf_pub.publish(self._encode(ns, t.tolist(), xi[:, (1, 2, 3, 0)].tolist()))
        self.published += 1
