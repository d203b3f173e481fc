"""Closed loop without ROS: :class:`vsd_core.physics.Physics` and :class:`VsdLaw` in one
process, for benchmarks, the report and as the reference the node set is checked against.

Each step the law reads the state at ``t_k``, its torque is held over ``[t_k, t_k + dt)``
(zero-order hold, as the lockstep sim does) and the physics advances one timestep.
Set-point ``i`` is active from the first step whose time reaches its ``t`` (compared
in integer nanoseconds, like the nodes' stamps). Frames: base_link; units SI.
"""

import math
from dataclasses import dataclass

import numpy as np

from vsd_core import arm, euler, quaternion
from vsd_core.kinematics import ArmModel
from vsd_core.physics import Physics
from vsd_controller import fast_law
from vsd_controller.law import VsdLaw

# Recorded per step: attribute of LawOutput -> its length ("n": one per joint of the arm).
_VECTOR_FIELDS = {
    "tau": "n", "tau_position": "n", "tau_orientation": "n", "tau_damping": "n", "tau_gravity": "n",
    "tau_posture": "n", "x": 3, "xi": 4, "e_p": 3, "xdot": 3, "w": 3, "eps_tilde": 3, "e_o": 3,
    "euler_zxy": 3, "euler_zyx": 3, "e_phi": 3, "tau_joint_limit": "n",
}
_SCALAR_FIELDS = (
    "eta_tilde", "theta_tilde", "E", "kinetic", "position_potential", "orientation_potential",
    "orientation_potential_paper", "D", "jacobian_condition", "joint_limit_potential", "rate_limited",
)


@dataclass(frozen=True, eq=False)
class Setpoint:
    """A set-point active from time ``t`` (s): position ``x_d`` (3,) m, ``xi_d`` (4,) [w, x, y, z]."""

    t: float
    x_d: np.ndarray
    xi_d: np.ndarray

    @classmethod
    def from_zxy_deg(cls, t, x_d, zxy_deg):
        """Set-point from the paper's notation: position (m) and ZXY angles (deg)."""
        return cls(float(t), np.array(x_d, dtype=float), euler.zxy_to_quaternion(np.radians(zxy_deg)))


class RunResult:
    """Arrays of one run, row k = step k at ``t[k]``; attribute access by name.

    ``t, q, qdot, applied_effort, segment, saturated`` and every recorded law output
    (``tau``, its terms, ``x, xi, e_p, e_o, eta_tilde, eps_tilde, E, D, ...``; see
    :class:`vsd_controller.law.LawOutput`). The last row's ``tau`` was computed but not
    applied; ``applied_effort[k]`` is what the actuators applied over step k.
    """

    def __init__(self, arrays, setpoints, dt, q0):
        self.arrays = arrays
        self.setpoints = tuple(setpoints)
        self.dt = dt
        self.q0 = q0

    def __getattr__(self, name):
        try:
            return self.__dict__["arrays"][name]
        except KeyError:
            raise AttributeError(name) from None

    def __len__(self):
        return len(self.arrays["t"])


def start_configuration(arm_model, x, xi, q0=None):
    """Joint angles (n,) rad that put ``ee_site`` at ``x`` (m), ``xi`` ([w, x, y, z]) by IK."""
    return arm_model.solve_ik(np.asarray(x, dtype=float), quaternion.to_matrix(quaternion.normalize(xi)), q0)


def run(setpoints, duration, law=None, physics=None, q0=None, start_pose=None):
    """Simulate ``duration`` s of the closed loop and return a :class:`RunResult`.

    ``setpoints``: :class:`Setpoint` list sorted by ``t``; the first must start at 0.
    Start at rest at ``q0`` (rad), else at the IK solution of ``start_pose = (x, xi)``
    seeded from ``home``, else at ``home``. ``law``/``physics`` default to the default
    arm description and gains. ``law``: a :class:`VsdLaw` (the reference: each step's
    :class:`LawOutput` copied field by field) or a :class:`vsd_controller.fast_law.FastLaw`
    (each step evaluated into its buffer, the buffer's row logged whole): the same arrays.
    """
    setpoints = sorted(setpoints, key=lambda s: s.t)
    if not setpoints or setpoints[0].t != 0.0:
        raise ValueError("setpoints must start with one at t = 0")
    if law is None:
        desc = arm.load_description()
        law = VsdLaw(ArmModel(desc))
    if physics is None:
        physics = Physics(model=law.arm_model.model)   # the same compiled arm, read-only in both
    if q0 is None and start_pose is not None:
        q0 = start_configuration(law.arm_model, *start_pose)
    if q0 is None:
        physics.reset_home()
    else:
        physics.set_state(np.asarray(q0, dtype=float))
    q0 = physics.q

    dt = physics.timestep
    dt_ns = round(dt * 1e9)
    n_steps = int(round(duration / dt))
    rows = n_steps + 1
    switch_ns = [round(s.t * 1e9) for s in setpoints]
    targets = [(np.asarray(s.x_d, dtype=float), quaternion.normalize(s.xi_d)) for s in setpoints]

    nv = physics.nv
    arrays = {"t": np.zeros(rows), "q": np.zeros((rows, nv)), "qdot": np.zeros((rows, nv)),
              "applied_effort": np.zeros((rows, nv)), "segment": np.zeros(rows, dtype=np.int32),
              "saturated": np.zeros(rows, dtype=bool)}
    arrays.update({name: np.zeros((rows, nv if n == "n" else n)) for name, n in _VECTOR_FIELDS.items()})
    arrays.update({name: np.zeros(rows) for name in _SCALAR_FIELDS})

    # Step k's law and log: a FastLaw into its buffer, logged whole (split at the end), else
    # the reference's LawOutput copied field by field; each returns the torque to apply.
    law_step, finish = (_fast_steps if _is_fast(law) else _reference_steps)(law, arrays, rows)
    data = physics.data
    t_log, q_log, qdot_log = arrays["t"], arrays["q"], arrays["qdot"]
    effort_log, segment_log = arrays["applied_effort"], arrays["segment"]
    segment = 0
    x_d, xi_d = targets[0]
    for k in range(rows):
        while segment + 1 < len(switch_ns) and k * dt_ns >= switch_ns[segment + 1]:
            segment += 1
            x_d, xi_d = targets[segment]
        tau = law_step(k, data.qpos, data.qvel, x_d, xi_d)
        t_log[k] = data.time
        q_log[k] = data.qpos
        qdot_log[k] = data.qvel
        segment_log[k] = segment
        if k < n_steps:
            physics.step(tau)          # Eq. (24): the law, Eq. (22), into the arm, Eq. (23)
            effort_log[k] = data.actuator_force
    finish()
    return RunResult(arrays, setpoints, dt, q0)


def _is_fast(law):
    """True for a law that evaluates into one buffer (:class:`vsd_controller.fast_law.FastLaw`)."""
    return callable(getattr(law, "evaluate", None)) and isinstance(getattr(law, "out", None), np.ndarray)


def _reference_steps(law, arrays, rows):
    """``(step, finish)`` of :func:`run` for a :class:`VsdLaw`: each step's :class:`LawOutput`
    copied field by field into ``arrays``."""
    saturated_log = arrays["saturated"]
    items = tuple((name, arrays[name]) for name in (*_VECTOR_FIELDS, *_SCALAR_FIELDS))
    compute = law.compute

    def step(k, q, qdot, x_d, xi_d):
        out = compute(q, qdot, x_d, xi_d)
        saturated_log[k] = out.saturated
        for name, log in items:
            log[k] = getattr(out, name)
        return out.tau

    return step, lambda: None


def _fast_steps(law, arrays, rows):
    """``(step, finish)`` of :func:`run` for a :class:`FastLaw`: each step's whole buffer
    (:data:`fast_law.FIELDS`) is one row of a (rows, len(out)) log, split into ``arrays``'
    named columns at the end (the same columns, shapes and dtypes as the reference's)."""
    parts = fast_law.slices(law.n_joints)
    width = law.out.size
    if max(s.stop for s in parts.values()) != width:
        raise ValueError(f"the law's buffer has {width} values, fast_law.FIELDS lays out "
                         f"{max(s.stop for s in parts.values())}")
    log = np.zeros((rows, width))
    tau = parts["tau"]
    evaluate = law.evaluate

    def step(k, q, qdot, x_d, xi_d):
        out = evaluate(q, qdot, x_d, xi_d)
        log[k] = out
        return out[tau]                # a view, read by physics.step before the next evaluate

    def finish():
        # The buffer's columns into the named arrays (copies: each its own contiguous array).
        arrays["saturated"][:] = log[:, parts["saturated"].start] != 0.0
        for name in _VECTOR_FIELDS:
            arrays[name][:] = log[:, parts[name]]
        for name in _SCALAR_FIELDS:
            arrays[name][:] = log[:, parts[name].start]

    return step, finish


def settling_time(result, segment=0, tol_p=1e-3, tol_o=math.radians(0.1)):
    """First time (s, from the segment's start) after which |e_p| < ``tol_p`` m and the
    orientation error angle < ``tol_o`` rad for the rest of the segment; ``inf`` if never."""
    rows = np.flatnonzero(result.segment == segment)
    inside = (np.linalg.norm(result.e_p[rows], axis=1) < tol_p) & (result.theta_tilde[rows] < tol_o)
    if not inside[-1]:
        return math.inf
    outside = np.flatnonzero(~inside)
    first = 0 if outside.size == 0 else outside[-1] + 1
    return float(result.t[rows[first]] - result.t[rows[0]])
