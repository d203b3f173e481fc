"""Euler angles (radians in code, degrees only in configs).

Both sequences are intrinsic and give the rotation of a frame relative to ``base_link``:

- ZXY, the paper's pose notation: ``R = Rz(a) Rx(b) Ry(c)``, angles ``(a, b, c)``;
  singular at ``b = +/-90 deg``.
- ZYX, the baseline controller's: ``R = Rz(yaw) Ry(pitch) Rx(roll)``, angles
  ``phi = (yaw, pitch, roll)``; singular at ``pitch = +/-90 deg``.

At a singularity the first angle is kept and the last is set to zero.
"""

import math

import numpy as np

from vsd_core import quaternion

# Below this |cos| of the middle angle the first and last axes are taken as aligned.
GIMBAL_COS = 1e-12
_TWO_PI = 2.0 * math.pi


def wrap(angle):
    """Wrap angles (rad, scalar or array) to the interval (-pi, pi]."""
    if isinstance(angle, float):
        return angle - _TWO_PI * math.ceil((angle - math.pi) / _TWO_PI)
    return angle - _TWO_PI * np.ceil((angle - math.pi) / _TWO_PI)


def _rx(t):
    c, s = math.cos(t), math.sin(t)
    return np.array(((1.0, 0.0, 0.0), (0.0, c, -s), (0.0, s, c)))


def _ry(t):
    c, s = math.cos(t), math.sin(t)
    return np.array(((c, 0.0, s), (0.0, 1.0, 0.0), (-s, 0.0, c)))


def _rz(t):
    c, s = math.cos(t), math.sin(t)
    return np.array(((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0)))


def zxy_to_matrix(angles):
    """``R = Rz(a) Rx(b) Ry(c)`` for ``angles = (a, b, c)`` in rad."""
    a, b, c = angles
    return _rz(a) @ _rx(b) @ _ry(c)


def matrix_to_zxy(R):
    """ZXY angles ``(a, b, c)`` (rad) of ``R``; ``b`` in [-pi/2, pi/2], ``a, c`` in (-pi, pi]."""
    (r00, r01, _), (r10, r11, _), (r20, r21, r22) = np.asarray(R, dtype=float).tolist()
    cb = math.hypot(r20, r22)
    b = math.atan2(r21, cb)
    if cb > GIMBAL_COS:
        a = math.atan2(-r01, r11)
        c = math.atan2(-r20, r22)
    else:
        a = math.atan2(r10, r00)
        c = 0.0
    return np.array((a, b, c))


def zyx_to_matrix(phi):
    """``R = Rz(yaw) Ry(pitch) Rx(roll)`` for ``phi = (yaw, pitch, roll)`` in rad."""
    yaw, pitch, roll = phi
    return _rz(yaw) @ _ry(pitch) @ _rx(roll)


def matrix_to_zyx(R):
    """ZYX angles ``(yaw, pitch, roll)`` (rad) of ``R``; pitch in [-pi/2, pi/2]."""
    (r00, r01, _), (r10, r11, _), (r20, r21, r22) = np.asarray(R, dtype=float).tolist()
    cp = math.hypot(r00, r10)
    pitch = math.atan2(-r20, cp)
    if cp > GIMBAL_COS:
        yaw = math.atan2(r10, r00)
        roll = math.atan2(r21, r22)
    else:
        yaw = math.atan2(-r01, r11)
        roll = 0.0
    return np.array((yaw, pitch, roll))


def zyx_rate_matrix(phi):
    """``T(phi)`` (3x3) with ``omega = T(phi) phi_dot``, ``omega`` in the base frame.

    Columns: the yaw axis ``z``, the pitch axis ``Rz(yaw) y`` and the roll axis
    ``Rz(yaw) Ry(pitch) x``; ``det T = -cos(pitch)``.
    """
    yaw, pitch = float(phi[0]), float(phi[1])
    cy, sy = math.cos(yaw), math.sin(yaw)
    cp, sp = math.cos(pitch), math.sin(pitch)
    return np.array(((0.0, -sy, cy * cp), (0.0, cy, sy * cp), (1.0, 0.0, -sp)))


def zyx_rate_matrix_inverse(phi, min_cos=0.0):
    """``T(phi)^-1`` (3x3), ``phi_dot = T^-1 omega``, with ``|cos(pitch)|`` held at or above
    ``min_cos`` so that it stays finite at the singularity (where it is ~``1/min_cos``)."""
    yaw, pitch = float(phi[0]), float(phi[1])
    cy, sy = math.cos(yaw), math.sin(yaw)
    cp, sp = math.cos(pitch), math.sin(pitch)
    if abs(cp) < min_cos:
        cp = math.copysign(min_cos, cp)
    return np.array(((sp * cy / cp, sp * sy / cp, 1.0), (-sy, cy, 0.0), (cy / cp, sy / cp, 0.0)))


def zxy_to_quaternion(angles):
    """Quaternion ``[w, x, y, z]`` of ZXY angles (rad)."""
    return quaternion.from_matrix(zxy_to_matrix(angles))


def zyx_to_quaternion(phi):
    """Quaternion ``[w, x, y, z]`` of ZYX angles ``(yaw, pitch, roll)`` (rad)."""
    return quaternion.from_matrix(zyx_to_matrix(phi))
