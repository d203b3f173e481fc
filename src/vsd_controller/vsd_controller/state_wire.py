"""vsd_msgs/ControllerState as CDR bytes straight from a :class:`LawOutput` (no rclpy objects).

Filling the ~80 fields of the message object and rclpy's conversion of it to C cost more per
step than the control law; one ``struct.pack`` of the same values is ~5x cheaper (see
:mod:`vsd_core.wire`). The field order below mirrors ``vsd_msgs/msg/ControllerState.msg``;
the controller node checks this encoder against rclpy's serialization of the same message at
start-up and falls back to message objects if the two ever differ (e.g. after a field is added).
"""
from __future__ import annotations

import numpy as np

from vsd_core import quaternion, wire

# pose (7), setpoint (7), velocity (6), e_p (3), eta_tilde, eps_tilde (3), e_o (3),
# orientation_error_angle, euler_zxy (3), euler_zyx (3), e_phi (3), jacobian_condition,
# energy, kinetic_energy, position_potential, orientation_potential,
# orientation_potential_paper, dissipation: all float64, contiguous on the wire.
N_DOUBLES = 47
N_TORQUE_TERMS = 6          # tau, tau_position, tau_orientation, tau_damping, tau_gravity, tau_posture


class ControllerStateEncoder:
    """Encodes ControllerState for ``n`` joints stamped in ``frame_id``."""

    def __init__(self, frame_id, n):
        self.frame_id = frame_id
        self.n = n
        self._layouts = {}     # orientation_error string -> (Struct, constant string args)

    def _layout(self, orientation_error):
        entry = self._layouts.get(orientation_error)
        if entry is None:
            layout = (wire.header_layout(wire.Layout(), self.frame_id)
                      .string(orientation_error).scalar('?').scalar('d', N_DOUBLES))
            for _ in range(N_TORQUE_TERMS):
                layout.doubles(self.n)
            layout.scalar('?')
            strings = (*wire.string_args(self.frame_id), *wire.string_args(orientation_error))
            entry = self._layouts[orientation_error] = (layout.build(), strings)
        return entry

    def encode(self, sec, nanosec, orientation_error, setpoint_active, x_d, xi_d, out,
               jacobian_condition):
        """Bytes of the state answering the joint state stamped (sec, nanosec).

        ``x_d`` (3,) m and ``xi_d`` (4,) [w, x, y, z]: the set-point in use; ``out``: the
        law's :class:`~vsd_controller.law.LawOutput`; ``jacobian_condition`` as published.
        """
        s, strings = self._layout(orientation_error)
        doubles = np.concatenate((
            out.x, quaternion.to_xyzw(out.xi), x_d, quaternion.to_xyzw(xi_d), out.xdot, out.w,
            out.e_p, (out.eta_tilde,), out.eps_tilde, out.e_o, (out.theta_tilde,),
            out.euler_zxy, out.euler_zyx, out.e_phi,
            (jacobian_condition, out.E, out.kinetic, out.position_potential,
             out.orientation_potential, out.orientation_potential_paper, out.D))).tolist()
        n = self.n
        return wire.ENCAPSULATION + s.pack(
            sec, nanosec, *strings, bool(setpoint_active), *doubles,
            n, *out.tau.tolist(), n, *out.tau_position.tolist(), n, *out.tau_orientation.tolist(),
            n, *out.tau_damping.tolist(), n, *out.tau_gravity.tolist(), n, *out.tau_posture.tolist(),
            bool(out.saturated))
