"""vsd_msgs/ControllerState as CDR bytes straight from the law's buffer (no rclpy objects).

Filling the ~80 fields of the message object and rclpy's conversion of it to C cost more per
step than the control law. Here the message is one preallocated ``bytearray`` (its strings and
lengths written once, from the layout of the message definition, :func:`vsd_ros.wire.layout`,
the layout the bag analysis reads the topic with); per state one call of the compiled
``vsd_controller._fastlaw.scatter`` copies the law's values into it by a table of (byte
offset, law index) pairs (:data:`FIELDS` says which message field takes which law term), then
the stamp and flags are set and the bytes copied out. The set-point is written only when a new
one is passed. Without the extension the same table is applied in Python. The controller node
checks this encoder against rclpy's serialization of the same message at start-up and falls
back to message objects if the two ever differ (e.g. after a field is added).
"""
from __future__ import annotations

import struct

import numpy as np

from vsd_controller import fast_law
from vsd_controller.fast_law import _fastlaw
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
_F8 = struct.Struct('<d')


class _Message:
    """The bytes of one layout (one orientation_error string) and its offset tables."""

    def __init__(self, frame_id, n, orientation_error):
        layout = wire.layout(CONTROLLER_STATE, strings={
            'header.frame_id': frame_id, 'orientation_error': orientation_error},
            lengths={term: n for term in TORQUE_TERMS})
        self.buffer = bytearray(layout.packer([]).pack())   # strings and lengths, zeros elsewhere
        fields = layout.fields

        def offsets(path, length):
            """Byte offsets of the float64 field `path` (an array, a scalar, or a vector's or
            quaternion's x, y, z(, w) for `length` 3 (4))."""
            if path in fields:
                off, dtype, shape = fields[path]
                names = [path]
                offs = [off + 8 * i for i in range(shape[0])] if shape else [off]
            else:
                names = [f'{path}.{c}' for c in (_XYZW if length == 4 else _XYZ)]
                offs = [fields[name][0] for name in names]
            if any(fields[name][1] != '<f8' for name in names) or len(offs) != length:
                raise ValueError(f'{CONTROLLER_STATE}.{path} is not float64[{length}]')
            return offs

        law = fast_law.slices(n)
        pairs = []
        for path, term in FIELDS:
            s = law[term]
            terms = list(range(s.start, s.stop))
            if term == 'xi':
                terms = [int(i) for i in quaternion.to_xyzw(np.array(terms, dtype=float))]
            pairs += zip(offsets(path, len(terms)), terms)
        self.pairs = np.array(pairs, dtype=np.int64)
        self.setpoint = offsets('setpoint.position', 3) + offsets('setpoint.orientation', 4)
        self.last_setpoint = None
        self.jacobian_condition = offsets('jacobian_condition', 1)[0]
        self.stamp = fields['header.stamp.sec'][0]
        self.setpoint_active = fields['setpoint_active'][0]
        self.saturated = fields['saturated'][0]
        self.saturated_at = law['saturated'].start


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

        ``x_d`` (3,) m and ``xi_d`` (4,) [w, x, y, z]: the set-point in use (written when other
        objects than the last call's are passed: pass new arrays, do not change them in
        place); ``values``: the law's buffer (:attr:`vsd_controller.fast_law.FastLaw.out`);
        ``jacobian_condition`` as published.
        """
        m = self._message(orientation_error)
        buffer = m.buffer
        last = m.last_setpoint
        if last is None or last[0] is not x_d or last[1] is not xi_d:
            for off, v in zip(m.setpoint, [*x_d, *quaternion.to_xyzw(xi_d)]):
                _F8.pack_into(buffer, off, v)
            m.last_setpoint = (x_d, xi_d)
        if _fastlaw is not None:
            _fastlaw.scatter(buffer, values, m.pairs)
        else:
            for off, i in m.pairs.tolist():
                _F8.pack_into(buffer, off, values[i])
        _F8.pack_into(buffer, m.jacobian_condition, jacobian_condition)
        _STAMP.pack_into(buffer, m.stamp, sec, nanosec)
        buffer[m.setpoint_active] = 1 if setpoint_active else 0
        buffer[m.saturated] = 1 if values[m.saturated_at] else 0
        return bytes(buffer)
