"""vsd_msgs/ControllerState as CDR bytes straight from the law's buffer (no rclpy objects).

Filling the ~80 fields of the message object and rclpy's conversion of it to C cost more per
step than the control law. Here the message is one preallocated ``bytearray`` (its strings and
lengths written once, from the layout of the message definition, :func:`vsd_ros.wire.layout`,
the layout the bag analysis reads the topic with); per state the law's values are scattered
into it by one index table (:data:`FIELDS` says which message field takes which law term) and
the stamp and flags are set: a few numpy calls and one ``bytes`` copy. Every float64 of the
message lies at the same offset modulo 8 (XCDR1 aligns them to 8 from the payload's start),
so one float64 view of the bytearray reaches all of them. The controller node checks this
encoder against rclpy's serialization of the same message at start-up and falls back to
message objects if the two ever differ (e.g. after a field is added).
"""
from __future__ import annotations

import struct

import numpy as np

from vsd_controller import fast_law
from vsd_core import quaternion
from vsd_ros import wire

CONTROLLER_STATE = 'vsd_msgs/msg/ControllerState'
TORQUE_TERMS = ('tau', 'tau_position', 'tau_orientation', 'tau_damping', 'tau_gravity',
                'tau_posture')
# Message field (a vector's or point's x, y, z; a quaternion's x, y, z, w) <- law term
# (vsd_controller.fast_law.FIELDS). The orientation goes through quaternion.to_xyzw, the one
# conversion between the law's [w, x, y, z] and geometry_msgs' order.
FIELDS = (
    ('pose.position', 'x'), ('pose.orientation', 'xi'), ('velocity.linear', 'xdot'),
    ('velocity.angular', 'w'), ('e_p', 'e_p'), ('eta_tilde', 'eta_tilde'),
    ('eps_tilde', 'eps_tilde'), ('e_o', 'e_o'), ('orientation_error_angle', 'theta_tilde'),
    ('euler_zxy', 'euler_zxy'), ('euler_zyx', 'euler_zyx'), ('e_phi', 'e_phi'),
    ('energy', 'E'), ('kinetic_energy', 'kinetic'), ('position_potential', 'position_potential'),
    ('orientation_potential', 'orientation_potential'),
    ('orientation_potential_paper', 'orientation_potential_paper'), ('dissipation', 'D'),
    *((t, t) for t in TORQUE_TERMS),
)
_XYZ, _XYZW = ('x', 'y', 'z'), ('x', 'y', 'z', 'w')
_STAMP = struct.Struct('<iI')


class _Message:
    """The bytes of one layout (one orientation_error string) and its index tables."""

    def __init__(self, frame_id, n, orientation_error):
        layout = wire.layout(CONTROLLER_STATE, strings={
            'header.frame_id': frame_id, 'orientation_error': orientation_error},
            lengths={term: n for term in TORQUE_TERMS})
        self.buffer = bytearray(layout.packer([]).pack())   # strings and lengths, zeros elsewhere
        fields = layout.fields
        first = fields['pose.position.x'][0]
        self.f8 = np.frombuffer(self.buffer, '<f8', offset=first % 8,
                                count=(len(self.buffer) - first % 8) // 8)

        def index(path):
            off, dtype, shape = fields[path]
            if dtype != '<f8' or off % 8 != first % 8:
                raise ValueError(f'{CONTROLLER_STATE}.{path} is not an aligned float64')
            return (off - first % 8) // 8

        def indices(path, length):
            if path in fields and fields[path][2]:          # a float64[] of the arm's length
                start = index(path)
                return list(range(start, start + length))
            parts = _XYZW if length == 4 else _XYZ if length == 3 else None
            return [index(f'{path}.{c}') for c in parts] if parts else [index(path)]

        law = fast_law.slices(n)
        dst, src = [], []
        for path, term in FIELDS:
            s = law[term]
            terms = list(range(s.start, s.stop))
            if term == 'xi':
                terms = [int(i) for i in quaternion.to_xyzw(np.array(terms, dtype=float))]
            dst += indices(path, len(terms))
            src += terms
        self.src, self.dst = np.array(src, dtype=np.intp), np.array(dst, dtype=np.intp)
        self.values = np.zeros(len(src))
        self.x_d = indices('setpoint.position', 3)[0]
        self.xi_d = np.array(indices('setpoint.orientation', 4), dtype=np.intp)
        self.xyzw = np.zeros(4)
        self.xyzw_of = np.array([int(i) for i in quaternion.to_xyzw(np.arange(4.0))], dtype=np.intp)
        self.jacobian_condition = index('jacobian_condition')
        self.setpoint_active = fields['setpoint_active'][0]
        self.saturated = fields['saturated'][0]
        self.saturated_at = law['saturated'].start
        self.stamp = fields['header.stamp.sec'][0]


class ControllerStateEncoder:
    """Encodes ControllerState for ``n`` joints stamped in ``frame_id``."""

    def __init__(self, frame_id, n):
        self.frame_id = frame_id
        self.n = n
        self._messages = {}     # orientation_error string -> _Message of its layout

    def _message(self, orientation_error):
        m = self._messages.get(orientation_error)
        if m is None:
            m = self._messages[orientation_error] = _Message(self.frame_id, self.n, orientation_error)
        return m

    def encode(self, sec, nanosec, orientation_error, setpoint_active, x_d, xi_d, values,
               jacobian_condition):
        """Bytes of the state answering the joint state stamped (sec, nanosec).

        ``x_d`` (3,) m and ``xi_d`` (4,) [w, x, y, z]: the set-point in use; ``values``: the
        law's buffer (:attr:`vsd_controller.fast_law.FastLaw.out`); ``jacobian_condition``
        as published.
        """
        m = self._message(orientation_error)
        f8 = m.f8
        np.take(values, m.src, out=m.values)
        f8[m.dst] = m.values
        f8[m.x_d:m.x_d + 3] = x_d
        np.take(xi_d, m.xyzw_of, out=m.xyzw)
        f8[m.xi_d] = m.xyzw
        f8[m.jacobian_condition] = jacobian_condition
        buffer = m.buffer
        _STAMP.pack_into(buffer, m.stamp, sec, nanosec)
        buffer[m.setpoint_active] = 1 if setpoint_active else 0
        buffer[m.saturated] = 1 if values[m.saturated_at] else 0
        return bytes(buffer)
