"""Standard Denavit-Hartenberg kinematics in plain numpy: the tests' independent oracle.

Frame i = frame i-1 * Rz(q_i + theta_offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i); all results
are in frame 0 (``base_link``). Too slow for the control loop; use
``vsd_core.kinematics.ArmModel`` there.
"""

import numpy as np


def link_transform(theta, d, a, alpha):
    """Homogeneous transform (4x4) of one standard DH row."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array((
        (ct, -st * ca, st * sa, a * ct),
        (st, ct * ca, -ct * sa, a * st),
        (0.0, sa, ca, d),
        (0.0, 0.0, 0.0, 1.0),
    ))


def frames(dh, q):
    """Transforms (n+1, 4, 4) of frames 0..n in frame 0 for DH rows ``dh`` (n, 4) at ``q``."""
    dh = np.asarray(dh, dtype=float)
    T = np.eye(4)
    out = [T]
    for (theta_offset, d, a, alpha), qi in zip(dh, q):
        T = T @ link_transform(qi + theta_offset, d, a, alpha)
        out.append(T)
    return np.array(out)


def forward(dh, q):
    """End-effector position (3,) m and rotation (3, 3) of frame n in frame 0."""
    T = frames(dh, q)[-1]
    return T[:3, 3].copy(), T[:3, :3].copy()


def jacobian(dh, q):
    """Geometric Jacobian (6, n) of frame n's origin: rows ``(Jp; Jo)``, frame 0.

    Revolute joint i turns about ``z_(i-1)`` through ``o_(i-1)``:
    ``Jp_i = z_(i-1) x (o_n - o_(i-1))``, ``Jo_i = z_(i-1)``.
    """
    T = frames(dh, q)
    z = T[:-1, :3, 2]
    o = T[:-1, :3, 3]
    o_n = T[-1, :3, 3]
    return np.vstack((np.cross(z, o_n - o).T, z.T))
