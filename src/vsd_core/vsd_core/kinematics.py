"""Kinematic and dynamic terms of the arm for the control law (base_link frame, SI units).

:class:`ArmModel` owns its own ``MjModel``/``MjData``, separate from any simulator, and
evaluates only what the law needs (``mj_kinematics``, ``mj_comPos``, ``mj_jacSite``,
``mj_rne``, ``mj_crb``) into preallocated arrays. The controller's 1 kHz path makes the same
calls on the same ``MjModel``/``MjData`` from C (``vsd_controller._fastlaw``); this class is
the readable reference its tests hold it to, and serves the goal node, IK and the runner.
"""

import math

import mujoco
import numpy as np

from vsd_core import arm, quaternion


class IKError(RuntimeError):
    """Raised when :meth:`ArmModel.solve_ik` does not reach the requested pose."""


class ArmModel:
    """End-effector pose, Jacobians, gravity torque and inertia matrix at a configuration.

    After :meth:`update` the attributes hold, for the given ``q`` (rad):

    - ``x`` (3,) m and ``R`` (3, 3): pose of ``ee_site`` in ``base_link``;
    - ``J`` (6, 7) with ``Jp = J[:3]`` (m/rad) and ``Jo = J[3:]`` (1): ``xdot = Jp qdot``,
      ``w = Jo qdot``, both in the base frame;
    - ``g`` (n,) N m: the pure gravity torque ``g(q)`` (inverse dynamics at zero velocity
      and acceleration; no Coriolis term);
    - ``H`` (n, n) kg m^2: the joint-space inertia matrix, armature included.

    These arrays are overwritten by the next :meth:`update`; copy them to keep them.
    """

    def __init__(self, desc=None, model=None):
        self.model = model if model is not None else arm.build_model(desc)   # default: the installed arm
        self.data = mujoco.MjData(self.model)
        self.site_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, arm.EE_SITE)
        nv = self.model.nv
        # qvel stays zero in this MjData, so mj_rne(flg_acc=0) yields g(q) alone.
        self.data.qvel[:] = 0.0
        self.x = self.data.site_xpos[self.site_id]
        self.R = self.data.site_xmat[self.site_id].reshape(3, 3)
        self.J = np.zeros((6, nv))
        self.Jp = self.J[:3]
        self.Jo = self.J[3:]
        self.g = np.zeros(nv)
        self.H = np.zeros((nv, nv))
        self._qpos = self.data.qpos
        self.home = self.model.key(arm.HOME_KEY).qpos.copy()
        self.joint_range = self.model.jnt_range.copy()

    def update(self, q, inertia=True):
        """Evaluate x, R, J, g and (if ``inertia``) H at ``q`` (n,) rad."""
        m, d = self.model, self.data
        self._qpos[:] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_jacSite(m, d, self.Jp, self.Jo, self.site_id)
        mujoco.mj_rne(m, d, 0, self.g)          # g(q) of Eq. (22)/(23)
        if inertia:
            mujoco.mj_crb(m, d)
            mujoco.mj_fullM(m, d, self.H)       # H(q) of Eq. (23), (28)
        return self

    def kinetic_energy(self, qdot):
        """``1/2 qdot^T H qdot`` (J) at the last :meth:`update` (needs ``inertia=True``)."""
        return 0.5 * float(qdot.dot(self.H.dot(qdot)))

    def forward(self, q):
        """Copies of ``(x, R)`` at ``q`` (``mj_kinematics`` only: J, g and H are not updated;
        the goal node calls this on every joint state)."""
        self._qpos[:] = q
        mujoco.mj_kinematics(self.model, self.data)
        return self.x.copy(), self.R.copy()

    def solve_ik(self, x_d, R_d, q0=None, tol_p=1e-10, tol_o=1e-10, damping=1e-3, max_iter=500):
        """Joint angles (n,) rad with ``ee_site`` at ``x_d`` (m) and ``R_d`` (3x3), base frame.

        Damped least squares from ``q0`` (default: the ``home`` keyframe), clipped to the
        joint ranges; the redundant seventh degree of freedom stays near ``q0``. Raises
        :class:`IKError` if the position error does not fall below ``tol_p`` m and the
        angle error below ``tol_o`` rad within ``max_iter`` iterations.
        """
        x_d = np.asarray(x_d, dtype=float)
        R_d = np.asarray(R_d, dtype=float)
        xi_d = quaternion.from_matrix(R_d)
        q = np.array(self.home if q0 is None else q0, dtype=float)
        lo, hi = self.joint_range[:, 0], self.joint_range[:, 1]
        e = np.zeros(6)
        lam2 = damping * damping
        for _ in range(max_iter):
            self.update(q, inertia=False)
            e[:3] = x_d - self.x
            # Base-frame rotation vector from the current to the desired orientation.
            e[3:] = -(R_d @ quaternion.rotation_vector(quaternion.error(xi_d, quaternion.from_matrix(self.R))))
            err_p, err_o = float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:]))
            if err_p < tol_p and err_o < tol_o:
                return q
            J = self.J
            dq = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(6), e)
            step = float(np.max(np.abs(dq)))
            if step > 0.5:
                dq *= 0.5 / step
            q = np.clip(q + dq, lo, hi)
        raise IKError(
            f"IK did not converge in {max_iter} iterations: position error {err_p:.3g} m, "
            f"orientation error {math.degrees(err_o):.3g} deg; the pose may be out of reach or "
            f"blocked by the joint ranges (try another q0)")
