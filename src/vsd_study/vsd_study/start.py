"""Start configurations along the self-motion of a redundant arm (ROS-free).

The paper's arm is S-R-S: the axes of joints 1-3 meet at the shoulder S, those of joints 5-7
at the wrist W, joint 4 is the elbow E. For a fixed end-effector pose S and W are fixed and
the elbow can only turn on a circle about the line S-W: the one-parameter self-motion. We
name a configuration by that rotation, ``self_motion_deg``, right-handed about S -> W and
measured from the configuration the sim's IK picks (``ArmModel.solve_ik`` seeded from
``home``, i.e. the demo's start joints): 0 is the demo's start, other values are other IK
solutions of the same pose. :func:`arm_angle_deg` gives the absolute angle (from the upward
vertical half-plane through S-W) for reporting.

Arms that are not S-R-S (the Panda's and the Gen3's offsets at the elbow and wrist: no circle
for the elbow) have a self-motion too, a curve in joint space through the IK solution; there
``self_motion_deg`` is the arc length along it (deg, the 2-norm of the joint changes), walked
along the null space of the Jacobian ``J`` (6x7, one null direction) from the sim's IK
solution, positive where the null direction's largest joint component grows at that start
(:func:`null_space_direction`). ``arm_angle_deg`` has no meaning there (None).

Units: rad for joints, deg for the self-motion angle, m, base_link.
"""
import math

import mujoco
import numpy as np

from vsd_core import quaternion
from vsd_core.kinematics import IKError

STEP_DEG = 10.0          # continuation step along the self-motion (keeps the IK on one branch)
ANGLE_TOL_DEG = 0.5      # the reached angle must be within this of the requested one


class SelfMotionError(ValueError):
    """The arm is not S-R-S, or the requested angle is outside the joint ranges at this pose."""


def _points(model):
    """Shoulder, elbow and wrist centres (base frame, m) at the last ``model.update``: the
    origins of the bodies moved by joints 2, 4 and 6 where they sit there (the paper's arm),
    else the axes' meeting points and joint 4's anchor (e.g. the iiwa's URDF frames)."""
    d = model.data
    if model._srs_bodies:
        return d.xpos[model._shoulder].copy(), d.xpos[model._elbow].copy(), d.xpos[model._wrist].copy()
    return (_meeting_point(d.xanchor[:3], d.xaxis[:3]), d.xanchor[3].copy(),
            _meeting_point(d.xanchor[4:7], d.xaxis[4:7]))


def _elbow_jacobian(model, jac):
    """Position Jacobian (3, nv) of the elbow point of :func:`_points` at the last update."""
    m, d = model.model, model.data
    if model._srs_bodies:
        mujoco.mj_jacBody(m, d, jac, None, model._elbow)
    else:
        mujoco.mj_jac(m, d, jac, None, d.xanchor[3], model._elbow)


def _prepare(model):
    """Body ids of the bodies moved by joints 2, 4 and 6, checked once per model: S-R-S
    (:func:`is_srs`), and whether those bodies' origins sit at S, E and W (|SE| and |EW|
    constant over q) or the axes give the points."""
    if getattr(model, '_srs_checked', False):
        return
    m = model.model
    if m.njnt != 7:
        raise SelfMotionError(f'self_motion_deg needs a 7-joint arm, this one has {m.njnt}')
    if not is_srs(model):
        raise SelfMotionError('the elbow circle needs an S-R-S arm (spherical shoulder and wrist about '
                              'the elbow, like the paper\'s); other arms walk the null space')
    model._shoulder, model._elbow, model._wrist = (int(m.jnt_bodyid[j]) for j in (1, 3, 5))
    rng = np.random.default_rng(0)
    lo, hi = model.joint_range[:, 0], model.joint_range[:, 1]
    lengths = []
    model._srs_bodies = True
    for _ in range(5):
        model.update(rng.uniform(lo, hi), inertia=False)
        s, e, w = _points(model)
        lengths.append((np.linalg.norm(e - s), np.linalg.norm(w - e)))
    lengths = np.array(lengths)
    model._srs_bodies = not (np.ptp(lengths, axis=0).max() > 1e-9 or lengths.min() < 1e-6)
    model._srs_checked = True


def _meeting_point(anchors, axes):
    """The point nearest to the lines ``anchors[i] + t axes[i]`` (least squares, m)."""
    A = sum(np.eye(3) - np.outer(a, a) for a in axes)
    b = sum((np.eye(3) - np.outer(a, a)) @ p for p, a in zip(anchors, axes))
    return np.linalg.lstsq(A, b, rcond=None)[0]


def _meet(anchors, axes, tol=1e-6):
    """True if the lines ``anchors[i] + t axes[i]`` pass through one point (within ``tol`` m)."""
    c = _meeting_point(anchors, axes)
    return all(np.linalg.norm((np.eye(3) - np.outer(a, a)) @ (c - p)) < tol for p, a in zip(anchors, axes))


def is_srs(model):
    """True for an S-R-S arm: 7 joints, the axes of joints 1-3 meet in one point (the shoulder)
    and those of joints 5-7 in another (the wrist), checked at a few random configurations."""
    cached = getattr(model, '_is_srs', None)
    if cached is not None:
        return cached
    m, d = model.model, model.data
    ok = m.njnt == 7
    rng = np.random.default_rng(1)
    for _ in range(3 if ok else 0):
        model.update(rng.uniform(model.joint_range[:, 0], model.joint_range[:, 1]), inertia=False)
        ok = ok and all(_meet(d.xanchor[list(js)], d.xaxis[list(js)]) for js in ((0, 1, 2), (4, 5, 6)))
    model._is_srs = bool(ok)
    return model._is_srs


def null_space_direction(model, q, previous=None):
    """Unit joint-space direction (7,) of the self-motion at ``q``: the null space of ``J``
    (6x7), signed like ``previous`` (continuity) or, without one, so that its largest
    component is positive."""
    model.update(q, inertia=False)
    n = np.linalg.svd(model.J)[2][-1]
    ref = previous if previous is not None else np.eye(len(n))[int(np.argmax(np.abs(n)))]
    return n if float(n.dot(ref)) >= 0.0 else -n


NULL_STEP_DEG = 2.0      # arc-length step along the null space (small: the IK corrects the drift)


def _null_space_walk(model, x, R, q_ref, angle_deg):
    """Joints at arc length ``angle_deg`` (deg) along the self-motion from ``q_ref`` (module
    docstring), each step a null-space move corrected back onto the pose by the IK."""
    lo, hi = model.joint_range[:, 0], model.joint_range[:, 1]
    target = math.radians(abs(angle_deg))
    sign = 1.0 if angle_deg > 0 else -1.0
    q, n, walked = q_ref.copy(), None, 0.0
    for _ in range(int(4 * math.degrees(target) / NULL_STEP_DEG) + 4):   # a bounded walk
        if walked >= target - 1e-12:
            return q
        h = min(math.radians(NULL_STEP_DEG), target - walked)
        n = null_space_direction(model, q, n)
        q_next = q + sign * h * n
        if np.any(q_next < lo) or np.any(q_next > hi):
            raise SelfMotionError(
                f'self_motion_deg = {angle_deg:g} is outside the joint ranges at this start pose '
                f'(the self-motion stops at {sign * math.degrees(walked):.1f} deg)')
        try:
            q_next = model.solve_ik(x, R, q0=q_next)
        except IKError as exc:
            raise SelfMotionError(f'self_motion_deg = {angle_deg:g}: {exc}') from None
        walked += float(np.linalg.norm(q_next - q))
        q = q_next
    if walked >= target - 1e-12:
        return q
    raise SelfMotionError(f'self_motion_deg = {angle_deg:g}: the walk along the null space stalled '
                          f'at {sign * math.degrees(walked):.1f} deg (a singular pose?)')


def _axis(s, w):
    n = w - s
    return n / np.linalg.norm(n)


def _rotate(v, n, angle):
    """Rodrigues: ``v`` turned by ``angle`` rad about the unit axis ``n``."""
    return (v * math.cos(angle) + np.cross(n, v) * math.sin(angle)
            + n * float(n.dot(v)) * (1.0 - math.cos(angle)))


def _signed_angle(a, b, n):
    """Angle (rad) from ``a`` to ``b`` about ``n``, both projected on the plane normal to ``n``."""
    a = a - n * n.dot(a)
    b = b - n * n.dot(b)
    return math.atan2(float(n.dot(np.cross(a, b))), float(a.dot(b)))


def arm_angle_deg(model, q):
    """Absolute self-motion angle (deg) of ``q``: the elbow's direction about S -> W, measured
    from the half-plane through S-W that contains the base's +z (the elbow-up plane); None for
    an arm that is not S-R-S."""
    if not is_srs(model):
        return None
    _prepare(model)
    model.update(q, inertia=False)
    s, e, w = _points(model)
    n = _axis(s, w)
    up = np.array([0.0, 0.0, 1.0])
    if abs(n.dot(up)) > 0.999:                # S-W vertical: measure from +x instead
        up = np.array([1.0, 0.0, 0.0])
    return math.degrees(_signed_angle(up, e - s, n))


def self_motion_deg(model, q, q_ref):
    """Self-motion angle (deg) of ``q`` relative to ``q_ref`` (the same end-effector pose)."""
    _prepare(model)
    model.update(q_ref, inertia=False)
    s, e_ref, w = _points(model)
    model.update(q, inertia=False)
    _, e, _ = _points(model)
    return math.degrees(_signed_angle(e_ref - s, e - s, _axis(s, w)))


def _elbow_ik(model, x, R, elbow, q, iters=200, damping=1e-3):
    """Damped least squares on the pose (6 rows) plus the elbow position (3 rows, consistent
    with the pose for an S-R-S arm) from ``q``; returns the joints (rad)."""
    m = model.model
    xi_d = quaternion.from_matrix(R)
    lo, hi = model.joint_range[:, 0], model.joint_range[:, 1]
    jac_e = np.zeros((3, m.nv))
    e = np.zeros(9)
    lam2 = damping * damping
    for _ in range(iters):
        model.update(q, inertia=False)
        e[:3] = x - model.x
        e[3:6] = -(R @ quaternion.rotation_vector(quaternion.error(xi_d, quaternion.from_matrix(model.R))))
        e[6:] = elbow - _points(model)[1]
        if float(np.abs(e).max()) < 1e-11:
            break
        _elbow_jacobian(model, jac_e)
        J = np.vstack((model.J, jac_e))
        dq = np.linalg.solve(J.T @ J + lam2 * np.eye(m.nv), J.T @ e)
        step = float(np.max(np.abs(dq)))
        if step > 0.3:
            dq *= 0.3 / step
        q = np.clip(q + dq, lo, hi)
    return q


def start_configuration(model, x, R, angle_deg=0.0):
    """Joints (7,) rad with the end effector at ``x`` (m), ``R`` (3x3) and the elbow turned by
    ``angle_deg`` about S -> W from the sim's IK solution (``solve_ik`` seeded from home).

    Walks along the self-motion in steps of at most ``STEP_DEG`` from that solution (one
    branch, deterministic). Raises :class:`SelfMotionError` if the joint ranges stop the elbow
    before ``angle_deg``, :class:`vsd_core.kinematics.IKError` if the pose is unreachable.
    """
    x = np.asarray(x, dtype=float)
    R = np.asarray(R, dtype=float)
    q_ref = model.solve_ik(x, R)
    if angle_deg == 0.0:
        return q_ref
    if not is_srs(model):
        return _null_space_walk(model, x, R, q_ref, angle_deg)
    _prepare(model)
    model.update(q_ref, inertia=False)
    s, e_ref, w = _points(model)
    n = _axis(s, w)
    steps = max(1, int(math.ceil(abs(angle_deg) / STEP_DEG)))
    q = q_ref
    for k in range(1, steps + 1):
        target = math.radians(angle_deg * k / steps)
        elbow = s + _rotate(e_ref - s, n, target)
        q = _elbow_ik(model, x, R, elbow, q)
    try:
        q = model.solve_ik(x, R, q0=q)           # the pose exactly (1e-10), the elbow stays put
    except IKError as exc:
        raise SelfMotionError(f'self_motion_deg = {angle_deg:g}: {exc}') from None
    reached = self_motion_deg(model, q, q_ref)
    if abs(reached - angle_deg) > ANGLE_TOL_DEG:
        raise SelfMotionError(
            f'self_motion_deg = {angle_deg:g} is outside the joint ranges at this start pose '
            f'(the elbow stops at {reached:.1f} deg)')
    return q
