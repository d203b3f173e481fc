"""Unit quaternions for orientation control (paper Sec. 2).

Convention, everywhere in vsd: a quaternion is a length-4 array ``[w, x, y, z]``
= ``[eta, eps_1, eps_2, eps_3]`` (MuJoCo's order), Hamilton product, and the quaternion
of a rotation matrix ``R`` maps vectors of the rotated frame into the reference frame
(``R = R_ref_to_frame`` as MuJoCo's ``xmat``).  ``geometry_msgs`` uses ``x, y, z, w``;
:func:`from_xyzw` and :func:`to_xyzw` are the only conversions between the two.

Orientation error (Eq. (10)/(11)): ``xi~ = xi_d^* xi`` is the quaternion of
``R~ = R_d^T R``, so its vector part ``eps~`` is expressed in the *desired* frame.
Rotate it with ``R_d`` to get the base frame (see ``vsd_controller.law``).
"""

import math

import numpy as np


def normalize(xi):
    """Return ``xi / |xi|`` as a new float array; raise ValueError on zero, NaN or Inf."""
    xi = np.asarray(xi, dtype=float)
    if xi.shape != (4,):
        raise ValueError(f"quaternion must have 4 elements [w, x, y, z], got shape {xi.shape}")
    n = math.sqrt(float(xi @ xi))
    if not math.isfinite(n):
        raise ValueError("quaternion contains NaN or Inf")
    if n < 1e-12:
        raise ValueError("quaternion has zero norm")
    return xi / n


def from_axis_angle(u, theta):
    """Quaternion of a rotation by ``theta`` rad about the unit axis ``u``, Eq. (2)."""
    u = np.asarray(u, dtype=float)
    u = u / np.linalg.norm(u)
    half = 0.5 * theta
    return np.concatenate(([math.cos(half)], math.sin(half) * u))  # Eq. (2)


def from_matrix(R):
    """Quaternion ``[w, x, y, z]`` with ``w >= 0`` of a rotation matrix ``R`` (3x3), Eq. (4).

    The paper's Eq. (4) takes every component from a diagonal square root and its sign
    from an off-diagonal difference; near 180 deg those differences vanish and their
    signs become noise. This is the same extraction arranged so that the largest of
    ``(4 eta^2, 4 eps_i^2)`` is taken from the square root and the others from sums and
    differences of off-diagonal elements divided by it, which is well conditioned for
    every rotation, including exactly 180 deg.
    """
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = np.asarray(R, dtype=float).tolist()
    trace = r00 + r11 + r22
    if trace >= r00 and trace >= r11 and trace >= r22:
        s = 2.0 * math.sqrt(max(trace + 1.0, 0.0))  # s = 4 eta, Eq. (4)
        w, x, y, z = 0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s
    elif r00 >= r11 and r00 >= r22:
        s = 2.0 * math.sqrt(max(1.0 + r00 - r11 - r22, 0.0))  # s = 4 eps_1, Eq. (4)
        w, x, y, z = (r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s
    elif r11 >= r22:
        s = 2.0 * math.sqrt(max(1.0 + r11 - r00 - r22, 0.0))  # s = 4 eps_2, Eq. (4)
        w, x, y, z = (r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s
    else:
        s = 2.0 * math.sqrt(max(1.0 + r22 - r00 - r11, 0.0))  # s = 4 eps_3, Eq. (4)
        w, x, y, z = (r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return np.array((w / n, x / n, y / n, z / n))


def to_matrix(xi):
    """Rotation matrix (3x3) of a unit quaternion ``[w, x, y, z]``."""
    w, x, y, z = np.asarray(xi, dtype=float).tolist()
    return np.array((
        (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)),
        (2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)),
        (2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)),
    ))


def conjugate(xi):
    """``xi^* = {eta, -eps}``, the quaternion of ``R^T``, Eq. (5)."""
    return np.array((xi[0], -xi[1], -xi[2], -xi[3]), dtype=float)  # Eq. (5)


def skew(v):
    """Skew-symmetric matrix ``[v]`` with ``[v] a = v x a``, Eq. (8)."""
    return np.array(((0.0, -v[2], v[1]), (v[2], 0.0, -v[0]), (-v[1], v[0], 0.0)))  # Eq. (8)


def multiply(xi1, xi2):
    """Hamilton product ``xi1 xi2`` (rotation ``xi2`` followed in the frame of ``xi1``), Eq. (7)."""
    w1, x1, y1, z1 = np.asarray(xi1, dtype=float).tolist()
    w2, x2, y2, z2 = np.asarray(xi2, dtype=float).tolist()
    # Eq. (7): [eta1, -eps1^T; eps1, eta1 I + [eps1]] [eta2; eps2]
    return np.array((
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ))


def error(xi_d, xi):
    """Quaternion error ``xi~ = xi_d^* xi`` (rotation ``R_d^T R``), Eq. (10)/(11).

    Returns ``[eta~, eps~]``; ``eps~`` is in the desired frame.
    """
    wd, xd, yd, zd = np.asarray(xi_d, dtype=float).tolist()
    w, x, y, z = np.asarray(xi, dtype=float).tolist()
    return np.array((
        w * wd + x * xd + y * yd + z * zd,  # Eq. (11): eta~ = eta eta_d + eps^T eps_d
        -w * xd + wd * x - (yd * z - zd * y),  # Eq. (11): eps~ = -eta eps_d + eta_d eps - [eps_d] eps
        -w * yd + wd * y - (zd * x - xd * z),
        -w * zd + wd * z - (xd * y - yd * x),
    ))


def propagation_matrix(xi):
    """``U(xi)`` (4x3) of the propagation rule ``xi_dot = 1/2 U(xi) omega``, Eq. (13).

    ``omega`` is the angular velocity in the frame ``xi`` rotates into (for ``xi~`` the
    desired frame); the lower 3x3 block is ``T(xi) = eta I + [eps]``.
    """
    eta, eps = float(xi[0]), np.asarray(xi[1:4], dtype=float)
    return np.vstack((-eps, eta * np.eye(3) + skew(eps)))  # Eq. (13)


def orientation_error(xi_tilde):
    """``e_o = 2 T^T(xi~) eps~ = 2 eta~ eps~ = sin(theta~) u~`` (3,), Eq. (14)/(15).

    Expressed in the frame of ``eps~`` (the desired frame for ``xi~ = xi_d^* xi``).
    The same for ``xi~`` and ``-xi~``; zero at ``theta~ = 0`` and at 180 deg.
    """
    eta, e1, e2, e3 = np.asarray(xi_tilde, dtype=float).tolist()
    return np.array((2.0 * eta * e1, 2.0 * eta * e2, 2.0 * eta * e3))  # Eq. (14)


def angle(xi):
    """Rotation angle in [0, pi] rad of a unit quaternion (hemisphere-independent), Eq. (2)."""
    w, x, y, z = np.asarray(xi, dtype=float).tolist()
    return 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), abs(w))  # Eq. (2): eta = cos(theta/2), |eps| = sin(theta/2)


def rotation_vector(xi):
    """``theta u`` (3,) with theta in [0, pi]: the log map, in the frame of ``eps``."""
    w, v = float(xi[0]), np.asarray(xi[1:4], dtype=float)
    if w < 0.0:
        w, v = -w, -v
    s = math.sqrt(float(v @ v))
    if s < 1e-15:
        return 2.0 * v
    return (2.0 * math.atan2(s, w) / s) * v


def from_xyzw(xyzw):
    """``[w, x, y, z]`` array from a ``geometry_msgs`` ``(x, y, z, w)`` sequence."""
    x, y, z, w = xyzw
    return np.array((w, x, y, z), dtype=float)


def to_xyzw(xi):
    """``geometry_msgs`` order ``(x, y, z, w)`` tuple of floats from ``[w, x, y, z]``."""
    return float(xi[1]), float(xi[2]), float(xi[3]), float(xi[0])
