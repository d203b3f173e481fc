"""The virtual spring-damper control law of the paper, Eq. (22), without ROS.

``tau = -Jp^T (cp xdot + kp e_p) - Jo^T (co w + ko e_o) - C0 qdot + g(q)``

with ``e_p = x - x_d`` and ``e_o = R_d (2 eta~ eps~)``. Every vector is in ``base_link``
except ``eps~``, which Eq. (10) gives in the desired frame: ``Jo`` maps ``qdot`` to the
base-frame angular velocity, so ``e_o`` must be rotated into the base frame before it
meets ``Jo^T`` (left in the desired frame the arm settles at a wrong pose and the
energy below rises).

Units: m, rad, s, N, N m. Quaternions are ``[w, x, y, z]``.

The Euler baseline of Sec. 4.2 replaces the orientation term by
``-Ja^T (co phidot + ko e_phi)`` with ZYX angles ``phi``, ``e_phi = wrap(phi - phi_d)``
and ``Ja = T(phi)^-1 Jo``; it is singular at pitch = +/-90 deg. There ``|cos(pitch)|`` is
held at ``euler_min_cos`` so that ``T^-1`` stays finite (gains ~``1/euler_min_cos``): the
torque saturates and ``cond(Ja)`` reports it, as a plain inverse would but without NaN.

The law's parameters are defined once, in :data:`PARAMETERS` (a ``vsd_ros.params`` table: plain
Python, no rclpy): the controller node declares exactly these, and :class:`Gains` /
:class:`LawOptions` take their defaults and validation from them.
"""

import math
from dataclasses import dataclass, fields, replace
from pathlib import Path

import numpy as np
import yaml

from vsd_core import arm, euler, quaternion
from vsd_core.kinematics import ArmModel
from vsd_ros.params import ParamSpec, coerce   # plain Python: the table, not rclpy

ORIENTATION_ERRORS = ("quaternion", "euler_zyx")
# cond(Ja) above this is reported as ill-conditioned. Away from the singularity cond(Ja) of
# this arm is ~2-20 (that of Jo); near it cond(T(phi)) grows as 1/|cos(pitch)|.
ILL_CONDITIONED = 100.0


def _gain(name, default, unit, what):
    return ParamSpec(name, default, f"{what}, {unit}.", low=0.0, low_exclusive=True)


# The law's parameters: the one definition of their names, defaults, bounds and descriptions.
# The controller node declares exactly these (its parameter table, `ros2 param describe`, the
# README's table, config/vsd.yaml are checked against them) and Gains / LawOptions below take
# their defaults and their validation from them.
PARAMETERS = (
    _gain("kp", 400.0, "N/m", "Position stiffness k_p of Eq. (22)"),
    _gain("cp", 40.0, "N s/m", "Position damping c_p of Eq. (22)"),
    _gain("ko", 40.0, "N m", "Orientation stiffness k_o of Eq. (22)"),
    _gain("co", 4.0, "N m s", "Orientation damping c_o of Eq. (22)"),
    # The per-joint vectors have no length here: the arm's joint count sets it (parameters()).
    ParamSpec("c0", [0.5], "Joint damping C0 = diag(c_1..c_n) of Eq. (22), N m s: one value (every joint) "
              "or one per joint.", low=0.0, low_exclusive=True,
              check=lambda v: None if len(v) else "expected one value or one per joint, got none"),
    ParamSpec("orientation_error", "quaternion", "Orientation feedback: quaternion e_o = 2 eta~ eps~ (Eq. 14) "
              "or the ZYX Euler baseline of Sec. 4.2.", choices=ORIENTATION_ERRORS),
    ParamSpec("gravity_compensation", True, "Add g(q) to the torque (Eq. 22)."),
    ParamSpec("saturate", True, "Clip each joint torque to effort_limits."),
    # Default []: the arm description's limits (the node declares those as the default).
    ParamSpec("effort_limits", [], "Symmetric joint torque limits, N m, one per joint (default: the arm "
              "description's).", low=0.0, low_exclusive=True),
    ParamSpec("posture_gain", 0.0, "Null-space posture stiffness toward the home keyframe, N m/rad "
              "(0 = off, the paper's law).", low=0.0, high=1e4),
    # The torque safety layer (docs/SAFETY.md): each option off by default, the paper's law.
    ParamSpec("max_torque_rate", [], "Per-joint torque rate limit, N m/s: |tau_k - tau_(k-1)| <= rate dt "
              "(dt: sim time since the last answered state, at most one step); one value (every joint) or "
              "one per joint; [] or 0 = off (for that joint). The first command is limited from the law's "
              "gravity term (g(q), or zero with gravity_compensation false: the robot's own hold). "
              "Changes the applied torque: dE/dt gains qdot^T (tau - tau_law).", low=0.0, high=1e6),
    ParamSpec("max_position_error", 0.0, "Clip the position error e_p in norm, m (0 = off): a saturated "
              "spring, its potential in E.", low=0.0, high=10.0),
    ParamSpec("max_orientation_error", 0.0, "Clip the rotation angle of the orientation error, rad, its "
              "axis kept (0 = off; quaternion mode only): a saturated spring, its potential in E.",
              low=0.0, high=math.pi),
    ParamSpec("joint_limit_margin", 0.0, "Joint-limit repulsion: a spring pushing away from a joint limit "
              "within this distance of it, rad (0 = off; less than half of each limited joint's range).",
              low=0.0, high=math.pi),
    ParamSpec("joint_limit_gain", 0.0, "Stiffness of the joint-limit repulsion, N m/rad (0 = off): a "
              "potential, in E.", low=0.0, high=1e4),
    ParamSpec("posture_stiffness", [], "Null-space posture stiffness per joint, N m/rad: one value or one per "
              "joint ([]: posture_gain on every joint; give one of the two).", low=0.0, high=1e4),
    ParamSpec("posture_damping", [], "Null-space posture damping per joint, N m s/rad, on the null-space "
              "velocity (dissipative): one value or one per joint ([] = none).", low=0.0, high=1e3),
    ParamSpec("max_posture_torque", 0.0, "Cap of the posture torque's norm |tau_posture|, N m (0 = no cap): "
              "scaled down as a whole, so it stays in the null space.", low=0.0, high=1e4),
)
# Options of the law that are no node parameter, checked by the same rules.
_OPTIONS = (
    ParamSpec("posture_q", [], "Posture of the null-space spring, rad, one per joint."),
    ParamSpec("euler_min_cos", 1e-6, "The Euler baseline's guard: the least |cos(pitch)| in T(phi)^-1.",
              low=0.0, low_exclusive=True),
)
_SPECS = {s.name: s for s in PARAMETERS + _OPTIONS}
# Dataclass field -> parameter name, where they differ (the paper's symbol C0, ROS's c0).
_PARAMETER_OF = {"C0": "c0"}
# Fields where None means "from the model": its actuator limits (also an empty list), its home.
_NONE_MEANS_DEFAULT = ("effort_limits", "posture_q")


# Allowed lengths of the per-joint vectors for an arm of n joints.
_LENGTHS = {"c0": lambda n: (1, n), "effort_limits": lambda n: (n,), "posture_q": lambda n: (n,),
            "max_torque_rate": lambda n: (0, 1, n), "posture_stiffness": lambda n: (0, 1, n),
            "posture_damping": lambda n: (0, 1, n)}


def parameters(effort_limits=None, n_joints=None):
    """The law's parameter table (:data:`PARAMETERS`) for an arm of ``n_joints`` joints (the
    per-joint vectors' lengths; default ``len(effort_limits)``, else any), with
    ``effort_limits`` (N m per joint, e.g. the arm description's) as that parameter's default."""
    if n_joints is None and effort_limits is not None:
        n_joints = len(effort_limits)
    out = []
    for s in PARAMETERS:
        if s.name == "effort_limits" and effort_limits is not None:
            s = replace(s, default=[float(v) for v in effort_limits])
        if n_joints is not None and s.name in _LENGTHS:
            s = replace(s, length=_LENGTHS[s.name](n_joints))
        out.append(s)
    return out


def check_lengths(gains, options, n_joints):
    """ValueError (the table's reason) unless the per-joint vectors of ``gains`` / ``options``
    fit an arm of ``n_joints`` joints."""
    for name, value in (("c0", gains.C0), ("effort_limits", options.effort_limits),
                        ("posture_q", options.posture_q), ("max_torque_rate", options.max_torque_rate),
                        ("posture_stiffness", options.posture_stiffness),
                        ("posture_damping", options.posture_damping)):
        if value is not None:
            reason = replace(_SPECS[name], length=_LENGTHS[name](n_joints)).validate(list(value))
            if reason:
                raise ValueError(reason)


def _default(name):
    d = _SPECS[name].default
    return tuple(d) if isinstance(d, list) else d


def _validated(obj):
    """Check every field of a Gains / LawOptions against its ParamSpec and store the plain
    value (float, bool, tuple); None stays None where the field allows it (``None``: the
    model's limits, the home keyframe). Raises ValueError naming the parameter."""
    for f in fields(obj):
        value = getattr(obj, f.name)
        if f.name in _NONE_MEANS_DEFAULT and (value is None or (
                hasattr(value, "__len__") and len(value) == 0)):
            object.__setattr__(obj, f.name, None)
            continue
        spec = _SPECS[_PARAMETER_OF.get(f.name, f.name)]
        reason = spec.validate(value)
        if reason:
            raise ValueError(reason)
        value = coerce(spec, value)
        object.__setattr__(obj, f.name, tuple(value) if isinstance(value, list) else value)


@dataclass(frozen=True)
class Gains:
    """Stiffness and damping of Eq. (22); every value finite and > 0.

    kp N/m, cp N s/m, ko N m (per unit of ``e_o = sin(theta~) u~``), co N m s,
    C0 = diag(C0) N m s, one value (every joint) or one per joint (the ROS parameter ``c0``;
    its length is checked against the arm by :class:`VsdLaw`).
    """

    kp: float = _default("kp")
    cp: float = _default("cp")
    ko: float = _default("ko")
    co: float = _default("co")
    C0: tuple = _default("c0")

    def __post_init__(self):
        _validated(self)


@dataclass(frozen=True)
class LawOptions:
    """Variants of the law.

    orientation_error: ``'quaternion'`` (the paper) or ``'euler_zyx'`` (baseline).
    gravity_compensation: add ``g(q)``. saturate: clamp ``tau`` to ``effort_limits``
    (N m per joint; ``None`` or empty: the model's actuator limits). posture_gain (N m/rad, 0 = off):
    a null-space spring towards ``posture_q`` (rad; ``None``: the ``home`` keyframe),
    which leaves the task-space wrench unchanged but is outside the energy balance.
    euler_min_cos: the baseline's guard, the least ``|cos(pitch)|`` used in ``T(phi)^-1``.

    The torque safety layer (docs/SAFETY.md; every option off by default): max_torque_rate
    (N m/s per joint, () / 0 = off), max_position_error (m) and max_orientation_error (rad)
    (0 = off), joint_limit_margin (rad) with joint_limit_gain (N m/rad) (0 = off),
    posture_stiffness / posture_damping (per joint; () = posture_gain / none) and
    max_posture_torque (N m, the norm; 0 = no cap).
    """

    orientation_error: str = _default("orientation_error")
    gravity_compensation: bool = _default("gravity_compensation")
    saturate: bool = _default("saturate")
    effort_limits: tuple = None
    posture_gain: float = _default("posture_gain")
    posture_q: tuple = None
    euler_min_cos: float = _default("euler_min_cos")
    max_torque_rate: tuple = _default("max_torque_rate")
    max_position_error: float = _default("max_position_error")
    max_orientation_error: float = _default("max_orientation_error")
    joint_limit_margin: float = _default("joint_limit_margin")
    joint_limit_gain: float = _default("joint_limit_gain")
    posture_stiffness: tuple = _default("posture_stiffness")
    posture_damping: tuple = _default("posture_damping")
    max_posture_torque: float = _default("max_posture_torque")

    def __post_init__(self):
        _validated(self)
        if self.max_orientation_error > 0.0 and self.orientation_error != "quaternion":
            raise ValueError("max_orientation_error: clips the quaternion error's angle; with "
                             f"orientation_error {self.orientation_error} it must be 0")
        if self.posture_gain > 0.0 and self.posture_stiffness:
            raise ValueError("posture_stiffness: give posture_gain (every joint) or posture_stiffness "
                             "(per joint), not both")

    @property
    def posture(self):
        """True if the null-space posture term is on (some stiffness or damping > 0)."""
        return self.posture_gain > 0.0 or any(v > 0.0 for v in self.posture_stiffness + self.posture_damping)


_NAMES = {s.name for s in PARAMETERS}
# The torque safety layer's parameters (docs/SAFETY.md): at their defaults (off) the law of before.
SAFETY_LAYER = ("max_torque_rate", "max_position_error", "max_orientation_error", "joint_limit_margin",
                "joint_limit_gain", "posture_stiffness", "posture_damping", "max_posture_torque")


def safety_layer_off(name, value):
    """True if ``name`` is a safety-layer parameter at its default (off): it changes nothing."""
    return name in SAFETY_LAYER and _SPECS[name].default == (list(value) if isinstance(value, tuple) else value)


# The parameter names of the gains (kp, cp, ko, co, c0) and of the options.
GAIN_NAMES = tuple(_PARAMETER_OF.get(f.name, f.name) for f in fields(Gains))
OPTION_NAMES = tuple(s.name for s in PARAMETERS if s.name not in GAIN_NAMES)


def config_from_parameters(params):
    """``(Gains, LawOptions)`` from a flat mapping of ROS parameter names (``kp`` ... ``c0``,
    ``orientation_error`` ... ``posture_gain``).

    Missing names keep the dataclass defaults; other names (the node's own) are ignored.
    Raises ValueError naming the offending parameter.
    """
    def given(cls):
        return {f.name: params[name] for f in fields(cls)
                for name in [_PARAMETER_OF.get(f.name, f.name)] if name in params and name in _NAMES}
    return Gains(**given(Gains)), LawOptions(**given(LawOptions))


def load_config(path=None, node="controller"):
    """``(Gains, LawOptions)`` from a ROS parameter YAML keyed by node name.

    Reads ``<node>: ros__parameters:`` (also ``/<node>``, and ``/**`` as a fallback
    underneath); default file ``vsd.yaml`` in :func:`vsd_core.arm.default_config_dir`.
    """
    path = Path(path) if path is not None else arm.default_config_dir() / "vsd.yaml"
    with open(path, encoding="utf-8") as f:
        doc = yaml.safe_load(f) or {}
    params = {}
    for key in ("/**", node, "/" + node.lstrip("/")):
        section = doc.get(key)
        if isinstance(section, dict):
            params.update(section.get("ros__parameters") or {})
    return config_from_parameters(params)


# ---- The torque safety layer (docs/SAFETY.md): one function per formula ----------------------

def clip_norm(e, limit):
    """``e`` scaled to norm ``limit`` if longer (limit 0 = off): the force of a saturated spring."""
    r = math.sqrt(float(e.dot(e)))
    if limit > 0.0 and r > limit:
        return e * (limit / r)                           # saturated spring: kp clip(e_p)
    return e


def saturated_potential(k, r2, limit):
    """Potential of the spring ``k`` whose force saturates at ``k limit`` (0 = off), at squared
    length ``r2``: 1/2 k r^2 inside, then linear (its gradient is the clipped force)."""
    if limit > 0.0 and r2 > limit * limit:
        return k * limit * (math.sqrt(r2) - 0.5 * limit)  # saturated spring: k m (r - m/2)
    return 0.5 * k * r2                                  # Eq. (28), 1/2 kp |e_p|^2


def clip_orientation_error(eta, eps, limit):
    """``2 eta~ eps~`` (Eq. 14, desired frame) with the error's rotation angle clipped at
    ``limit`` rad (0 = off), its axis kept: ``sin(min(theta~, limit)) u``, u the short-arc axis."""
    s2 = float(eps.dot(eps))
    theta = 2.0 * math.atan2(math.sqrt(s2), abs(eta))    # Eq. (2), theta~ in [0, pi]
    if limit > 0.0 and theta > limit:
        sign = -1.0 if eta < 0.0 else 1.0                # the short arc: xi~ and -xi~ are one rotation
        return eps * (sign * math.sin(limit) / math.sqrt(s2))  # clipped angle: sin(m) u
    return quaternion.orientation_error(np.concatenate(([eta], eps)))  # Eq. (14), 2 eta~ eps~


def orientation_potential_clipped(ko, eps, theta, limit):
    """Potential of ``ko`` times the (clipped) orientation error: ``2 ko (1 - eta~^2)`` =
    ``ko (1 - cos theta~)``, beyond ``limit`` (0 = off) continued linearly with slope ``ko sin(limit)``."""
    if limit > 0.0 and theta > limit:
        return ko * (1.0 - math.cos(limit)) + ko * math.sin(limit) * (theta - limit)  # saturated spring
    return 2.0 * ko * float(eps.dot(eps))                # DESIGN §1: 2 ko (1 - eta~^2)


def joint_limit_torque(q, lower, upper, margin, gain):
    """Repulsion from the joint limits (``lower`` / ``upper`` rad, +/-inf where none): a spring
    of ``gain`` N m/rad inside ``margin`` of a limit, zero outside (continuous at the margin)."""
    inside_low = np.minimum(q - (lower + margin), 0.0)   # <= 0 within the margin of the lower limit
    inside_high = np.maximum(q - (upper - margin), 0.0)  # >= 0 within the margin of the upper limit
    return -gain * (inside_low + inside_high)            # joint-limit spring: -k d


def joint_limit_potential(q, lower, upper, margin, gain):
    """The potential of :func:`joint_limit_torque`, J: 1/2 gain d^2 summed over the joints."""
    d = np.minimum(q - (lower + margin), 0.0) + np.maximum(q - (upper - margin), 0.0)
    return 0.5 * gain * float(d.dot(d))                  # joint-limit spring: 1/2 k d^2


def posture_torque(N, K, Dn, q, q0, qdot):
    """Null-space posture term: ``N (-K (q - q0) - Dn N qdot)`` with per-joint stiffness ``K``
    and damping ``Dn`` (its power ``-|Dn^1/2 N qdot|^2`` <= 0), ``N`` the null-space projector."""
    return N @ (-K * (q - q0) - Dn * (N @ qdot))        # posture spring-damper in the null space


def cap_norm(tau, cap):
    """``tau`` scaled down to norm ``cap`` N m if larger (0 = no cap): direction kept, so a
    null-space torque stays in the null space."""
    r = math.sqrt(float(tau.dot(tau)))
    if cap > 0.0 and r > cap:
        return tau * (cap / r)                           # posture cap: tau cap / |tau|
    return tau


def rate_limit(tau, tau_previous, rate, dt):
    """Each joint's torque within ``rate dt`` of the previous command (rate 0: that joint free)."""
    step = rate * dt
    limited = np.minimum(np.maximum(tau, tau_previous - step), tau_previous + step)  # |tau - tau_(k-1)| <= rate dt
    return np.where(rate > 0.0, limited, tau)


def rate_ramp(tau_previous, tau_target, rate, dt, max_steps):
    """The commands from ``tau_previous`` to ``tau_target``, one per step of ``dt`` s, each joint
    within ``rate dt`` of the one before (rate 0: that joint free): a straight line in ``k =
    ceil(max_j |tau_target - tau_previous|_j / (rate_j dt))`` steps, the last ``tau_target``
    itself; at most ``max_steps`` (every step then larger than ``rate dt``). (k, n) array, k >= 1."""
    delta = np.asarray(tau_target, dtype=float) - tau_previous
    steps = np.abs(delta[rate > 0.0]) / (rate[rate > 0.0] * dt)
    k = int(min(max(math.ceil(steps.max()) if steps.size else 1, 1), max(int(max_steps), 1)))
    return tau_previous + np.arange(1, k + 1)[:, None] / k * delta   # rate limit: |delta| / k <= rate dt


@dataclass(slots=True)
class LawOutput:
    """One evaluation of the law. Frames: base_link unless stated; units SI."""

    tau: np.ndarray                 # (n,) N m, command (saturated if options.saturate)
    tau_position: np.ndarray        # (n,) -Jp^T (cp xdot + kp e_p)
    tau_orientation: np.ndarray     # (n,) -Jo^T (co w + ko e_o), or the Euler baseline's
    tau_damping: np.ndarray         # (n,) -C0 qdot
    tau_gravity: np.ndarray         # (n,) g(q) (zero without gravity compensation)
    tau_posture: np.ndarray         # (n,) null-space posture term (zero when off)
    x: np.ndarray                   # (3,) m, end-effector position
    xi: np.ndarray                  # (4,) end-effector quaternion [w, x, y, z], w >= 0
    e_p: np.ndarray                 # (3,) m, x - x_d, Eq. (16)
    xdot: np.ndarray                # (3,) m/s, Jp qdot
    w: np.ndarray                   # (3,) rad/s, Jo qdot
    eta_tilde: float                # scalar part of xi~ = xi_d^* xi, Eq. (10)
    eps_tilde: np.ndarray           # (3,) vector part of xi~, DESIRED frame
    e_o: np.ndarray                 # (3,) R_d 2 eta~ eps~: Eq. (14) rotated to the base frame
    theta_tilde: float              # rad in [0, pi], angle of the orientation error, Eq. (2)
    euler_zxy: np.ndarray           # (3,) rad, ZXY angles (a, b, c) of the current pose
    euler_zyx: np.ndarray           # (3,) rad, ZYX angles (yaw, pitch, roll) of the current pose
    e_phi: np.ndarray               # (3,) rad, wrap(zyx - zyx_d), the baseline's error
    E: float                        # J, kinetic + position_potential + orientation_potential
    kinetic: float                  # J, 1/2 qdot^T H qdot
    position_potential: float       # J, 1/2 kp |e_p|^2
    orientation_potential: float    # J, 2 ko (1 - eta~^2), the potential of ko e_o (euler_zyx: 1/2 ko |e_phi|^2)
    orientation_potential_paper: float  # J, 1/2 ko (1 - eta~^2) as printed in Eq. (28)
    D: float                        # W, qdot^T C0 qdot + cp |xdot|^2 + co |w|^2 (|phidot|^2 for Euler)
    saturated: bool                 # some |tau| exceeded its limit (clamped if options.saturate)
    jacobian_condition: float       # cond(Ja) in euler_zyx mode, NaN in quaternion mode
    ill_conditioned: bool           # jacobian_condition > ILL_CONDITIONED
    tau_joint_limit: np.ndarray     # (n,) joint-limit repulsion (zero when off)
    joint_limit_potential: float    # J, its potential 1/2 k d^2 (in E)
    rate_limited: bool              # the torque rate limit changed some joint's torque


class VsdLaw:
    """Evaluates Eq. (22) for one state and set-point.

    ``arm_model`` is the law's own :class:`vsd_core.kinematics.ArmModel` (default: built
    from the default arm description); do not share it with other code. (``ArmModel.model``
    is the ``MjModel`` inside it.)
    """

    def __init__(self, arm_model=None, gains=None, options=None, memory=None):
        self.arm_model = arm_model if arm_model is not None else ArmModel()
        self.gains = gains if gains is not None else Gains()
        self.options = options if options is not None else LawOptions()
        n = self.n_joints = self.arm_model.model.nv
        check_lengths(self.gains, self.options, n)
        o, model = self.options, self.arm_model.model
        # The safety layer's per-joint vectors (zeros: off) and the joint limits (+/-inf: none).
        self.max_torque_rate = np.broadcast_to(np.array(o.max_torque_rate or (0.0,), dtype=float), (n,)).copy()
        self.timestep = float(model.opt.timestep)        # a command changes once per step at most
        limited = np.array([bool(model.jnt_limited[j]) for j in range(n)])
        self.joint_lower = np.where(limited, model.jnt_range[:n, 0], -np.inf)
        self.joint_upper = np.where(limited, model.jnt_range[:n, 1], np.inf)
        self._joint_limits_on = o.joint_limit_margin > 0.0 and o.joint_limit_gain > 0.0
        if o.joint_limit_margin > 0.0:
            half = 0.5 * (self.joint_upper - self.joint_lower)
            for j in np.flatnonzero(o.joint_limit_margin >= half):
                raise ValueError(f"joint_limit_margin: {o.joint_limit_margin} rad is not less than half of "
                                 f"joint {j + 1}'s range [{self.joint_lower[j]:.4f}, {self.joint_upper[j]:.4f}] rad")
        stiffness = o.posture_stiffness or (o.posture_gain,)
        self.posture_stiffness = np.broadcast_to(np.array(stiffness, dtype=float), (n,)).copy()
        self.posture_damping = np.broadcast_to(np.array(o.posture_damping or (0.0,), dtype=float), (n,)).copy()
        # The rate limit's memory: [have a previous command (0/1), its torque (n)]; FastLaw shares
        # one buffer between this law and its kernel (reset(), continue_from()).
        self.memory = np.zeros(n + 1) if memory is None else memory
        if self.memory.shape != (n + 1,) or self.memory.dtype != np.float64:
            raise ValueError(f"memory must be a float64 array of {n + 1} values")
        limits = self.options.effort_limits
        forcerange = self.arm_model.model.actuator_forcerange
        self.effort_limits = np.array(forcerange[:, 1] if limits is None else limits, dtype=float)
        self._limits = self.effort_limits.tolist()
        posture = self.options.posture_q
        self.posture_q = np.array(self.arm_model.home if posture is None else posture, dtype=float)
        self._C0 = np.broadcast_to(np.array(self.gains.C0, dtype=float), (n,)).copy()
        self._euler = self.options.orientation_error == "euler_zyx"
        self._zeros = np.zeros(n)
        self._eye = np.eye(n)
        self._setpoint_key = None
        self._setpoint_cache = None

    def _setpoint_terms(self, xi_d):
        """``R_d`` and the ZYX angles of ``xi_d``, recomputed only when it changes."""
        key = xi_d.tolist()
        if key != self._setpoint_key:
            R_d = quaternion.to_matrix(xi_d)
            self._setpoint_cache = (R_d, euler.matrix_to_zyx(R_d).tolist())
            self._setpoint_key = key
        return self._setpoint_cache

    @staticmethod
    def _checked(name, value, n):
        a = np.asarray(value, dtype=float)
        if a.shape != (n,):
            raise ValueError(f"{name} must have shape ({n},), got {a.shape}")
        # One dot product catches NaN and Inf; the elementwise test only runs on failure.
        if not math.isfinite(a.dot(a)):
            bad = "NaN or Inf" if not np.all(np.isfinite(a)) else "values too large"
            raise ValueError(f"{name} contains {bad}: {a.tolist()}")
        return a

    def reset(self):
        """Forget the previous command (a new run): the next one is rate-limited from the law's
        gravity term (g(q); zero with gravity_compensation false, where the robot adds g(q))."""
        self.memory[0] = 0.0

    def commanded(self, tau):
        """The command last applied was ``tau`` (n,) N m, not this law's (the hold sent when the
        controller stopped): the rate limit goes on from it."""
        self.memory[1:] = tau
        self.memory[0] = 1.0

    def continue_from(self, other):
        """Take the previous command of ``other`` (a law replaced at run time), so the rate limit
        holds across the change."""
        if other.memory.shape == self.memory.shape:
            self.memory[:] = other.memory

    @staticmethod
    def _dt(dt, timestep):
        """The rate limit's time step: the sim time since the last command, at most one step (a
        command held across a gap changes once, at one instant); one step if not given."""
        if dt is None:
            return timestep
        dt = float(dt)
        if not math.isfinite(dt) or dt < 0.0:
            raise ValueError(f"dt must be finite and >= 0, got {dt}")
        return min(dt, timestep)

    def posture_term(self, J, q, qdot):
        """The capped null-space posture torque (n,) N m at the Jacobian ``J`` (6, n) of ``q``."""
        N = self._eye - np.linalg.pinv(J) @ J               # null-space projector of J
        return cap_norm(posture_torque(N, self.posture_stiffness, self.posture_damping, q,
                                       self.posture_q, qdot), self.options.max_posture_torque)

    def compute(self, q, qdot, x_d, xi_d, dt=None):
        """Torque and its terms for joint state ``q`` (n,) rad, ``qdot`` (n,) rad/s and the
        set-point ``x_d`` (3,) m, ``xi_d`` (4,) ``[w, x, y, z]`` (normalised here). ``dt``: sim
        time since the previous call, s (the rate limit's; None: one step).

        Raises ValueError naming the argument for a wrong shape, NaN/Inf or a zero quaternion.
        """
        dt = self._dt(dt, self.timestep)
        q = self._checked("q", q, self.n_joints)
        qdot = self._checked("qdot", qdot, self.n_joints)
        x_d = self._checked("x_d", x_d, 3)
        xi_d = self._checked("xi_d", xi_d, 4)
        n2 = float(xi_d.dot(xi_d))
        if n2 < 1e-24:
            raise ValueError("xi_d is a zero quaternion")
        if abs(n2 - 1.0) > 1e-12:
            xi_d = xi_d / math.sqrt(n2)
        gains, options = self.gains, self.options
        kp, cp, ko, co = gains.kp, gains.cp, gains.ko, gains.co

        terms = self.arm_model.update(q)                     # x, R, Jp, Jo, g(q), H(q) at q
        Jp, Jo = terms.Jp, terms.Jo
        x = terms.x.copy()
        R = terms.R.copy()
        v = terms.J.dot(qdot)
        xdot, w = v[:3], v[3:]                               # xdot = Jp qdot, w = Jo qdot

        e_p = x - x_d                                        # Eq. (16)
        xi = quaternion.from_matrix(R)                       # Eq. (4)
        xi_tilde = quaternion.error(xi_d, xi)                # Eq. (9)-(11): R~ = R_d^T R as xi~ = xi_d^* xi
        eta_tilde = float(xi_tilde[0])
        eps_tilde = xi_tilde[1:]
        R_d, zyx_d = self._setpoint_terms(xi_d)
        e_o = R_d.dot(quaternion.orientation_error(xi_tilde))  # Eq. (14), desired -> base frame
        # The springs' errors, clipped where the safety layer says (else the same arrays).
        e_p_spring = clip_norm(e_p, options.max_position_error)
        e_o_spring = (R_d.dot(clip_orientation_error(eta_tilde, eps_tilde, options.max_orientation_error))
                      if options.max_orientation_error > 0.0 else e_o)

        tau_position = -(cp * xdot + kp * e_p_spring).dot(Jp)  # Eq. (22), -Jp^T (cp xdot + kp e_p)
        tau_damping = -self._C0 * qdot                       # Eq. (22), -C0 qdot
        tau_gravity = terms.g.copy() if options.gravity_compensation else self._zeros.copy()  # Eq. (22), g(q)

        euler_zyx = euler.matrix_to_zyx(R)
        e_phi = np.array([euler.wrap(a - b) for a, b in zip(euler_zyx.tolist(), zyx_d)])
        if self._euler:
            T_inv = euler.zyx_rate_matrix_inverse(euler_zyx, options.euler_min_cos)  # guarded T(phi)^-1
            Ja = T_inv.dot(Jo)                               # analytical Jacobian
            phidot = Ja.dot(qdot)
            tau_orientation = -(co * phidot + ko * e_phi).dot(Ja)  # -Ja^T (co phidot + ko e_phi), Sec. 4.2
            s = np.linalg.svd(Ja, compute_uv=False)
            jacobian_condition = float(s[0] / s[-1]) if s[-1] > 0.0 else math.inf
            rate_dissipation = co * float(phidot.dot(phidot))
        else:
            tau_orientation = -(co * w + ko * e_o_spring).dot(Jo)  # Eq. (22), -Jo^T (co w + ko e_o)
            jacobian_condition = math.nan
            rate_dissipation = co * float(w.dot(w))

        tau_posture = self.posture_term(terms.J, q, qdot) if options.posture else self._zeros.copy()
        if self._joint_limits_on:
            args = (q, self.joint_lower, self.joint_upper, options.joint_limit_margin, options.joint_limit_gain)
            tau_joint_limit, joint_potential = joint_limit_torque(*args), joint_limit_potential(*args)
        else:
            tau_joint_limit, joint_potential = self._zeros.copy(), 0.0

        tau = tau_position + tau_orientation + tau_damping + tau_gravity + tau_posture  # Eq. (22)
        if self._joint_limits_on:
            tau = tau + tau_joint_limit
        rate_limited = False
        if options.max_torque_rate:
            memory = self.memory
            previous = memory[1:] if memory[0] else tau_gravity   # the first command: from g(q) (or 0)
            limited = rate_limit(tau, previous, self.max_torque_rate, dt)
            rate_limited = bool(np.any(limited != tau))
            tau = limited
        limits = self.effort_limits
        saturated = any(abs(t) > lim for t, lim in zip(tau.tolist(), self._limits))
        if saturated and options.saturate:
            tau = np.minimum(np.maximum(tau, -limits), limits)
        # The previous command, kept with the limit off too: turned on at run time
        # (continue_from), the limit starts from the command last sent, not from g(q).
        self.commanded(tau)

        kinetic = terms.kinetic_energy(qdot)                 # Eq. (28), 1/2 qdot^T H qdot
        if options.max_position_error > 0.0:                # the saturated spring's potential
            position_potential = saturated_potential(kp, float(e_p.dot(e_p)), options.max_position_error)
        else:
            position_potential = 0.5 * kp * float(e_p.dot(e_p))  # Eq. (28); its rate kp xdot^T e_p by Eq. (26)
        one_minus_eta2 = float(eps_tilde.dot(eps_tilde))    # = 1 - eta~^2, without cancellation near 0
        theta_tilde = quaternion.angle(xi_tilde)
        if self._euler:
            orientation_potential = 0.5 * ko * float(e_phi.dot(e_phi))  # potential of ko e_phi, Sec. 4.2
        elif options.max_orientation_error > 0.0:
            orientation_potential = orientation_potential_clipped(ko, eps_tilde, theta_tilde,
                                                                  options.max_orientation_error)
        else:
            # Eq. (27): d/dt (1 - eta~^2) = eta~ eps~^T w = 1/2 w^T e_o (printed: 2 w^T e_o), so
            # the potential of ko e_o is 2 ko (1 - eta~^2) (DESIGN §1); zero iff Eq. (12) holds.
            orientation_potential = 2.0 * ko * one_minus_eta2
        D = (float(self._C0.dot(qdot * qdot)) + cp * float(xdot.dot(xdot))
             + rate_dissipation)                            # Eq. (25b), D = -dE/dt

        return LawOutput(
            tau=tau, tau_position=tau_position, tau_orientation=tau_orientation,
            tau_damping=tau_damping, tau_gravity=tau_gravity, tau_posture=tau_posture,
            x=x, xi=xi, e_p=e_p, xdot=xdot, w=w,
            eta_tilde=eta_tilde, eps_tilde=eps_tilde, e_o=e_o,
            theta_tilde=theta_tilde,
            euler_zxy=euler.matrix_to_zxy(R), euler_zyx=euler_zyx, e_phi=e_phi,
            # Eq. (28), the law's own potential (+ the joint-limit springs' when on)
            E=kinetic + position_potential + orientation_potential + joint_potential,
            kinetic=kinetic, position_potential=position_potential,
            orientation_potential=orientation_potential,
            orientation_potential_paper=0.5 * ko * one_minus_eta2,  # Eq. (28) as printed
            D=D, saturated=saturated,
            jacobian_condition=jacobian_condition,
            ill_conditioned=bool(jacobian_condition > ILL_CONDITIONED),
            tau_joint_limit=tau_joint_limit, joint_limit_potential=joint_potential,
            rate_limited=rate_limited,
        )
