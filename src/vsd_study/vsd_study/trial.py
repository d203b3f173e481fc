"""One trial: a pure function of its inputs (study invariants, scenario, point) -> one table row.

It builds the start configuration (IK, self-motion), the normalisation at that start, the
gains, runs the ROS-free closed loop (:func:`vsd_controller.runner.run`: the same physics and
law as the nodes, the compiled :class:`vsd_controller.fast_law.FastLaw`) for the study's
duration and computes the metrics with :func:`vsd_bag.metrics.segment_metrics` (the analysis
the demo's bags get). Every trial builds
fresh MuJoCo data (no solver warm start carried over from another trial), so the same trial
gives the same numbers on any worker, in any order.

**Normalisation** (at the start configuration ``q_s``, along the first step): with the
operational-space mobility ``Lambda^-1 = J H^-1 J^T`` (6x6; ``Lambda`` the operational-space
inertia), the effective mass along the position step ``u_p`` and the effective inertia about the
rotation axis ``u_o`` (base frame) are Khatib's

    m_p = 1 / (u_p^T [Lambda^-1]_pp u_p),     I_o = 1 / (u_o^T [Lambda^-1]_oo u_o),

the inertia a force along ``u_p`` (a moment about ``u_o``) meets. Then
``omega_p = sqrt(kp / m_p)``, ``zeta_p = cp / (2 sqrt(kp m_p))`` and the same for orientation.
C0 damps both channels too: its share along ``u_p`` is the damping of the dynamically consistent
motion ``qdot = H^-1 Jp^T u_p (m_p v)`` (velocity ``v`` along ``u_p``), ``c0_p = m_p^2 u_p^T Jp
H^-1 C0 H^-1 Jp^T u_p``, reported as ``zeta_p_c0``; ``zeta_p_total = zeta_p + zeta_p_c0``.
"""
from __future__ import annotations

import math
import time

import mujoco
import numpy as np

from vsd_bag import metrics as bag_metrics
from vsd_controller import runner
from vsd_controller.fast_law import FastLaw
from vsd_controller.law import config_from_parameters
from vsd_core import arm as core_arm
from vsd_core import euler, quaternion
from vsd_core.kinematics import ArmModel, IKError
from vsd_core.physics import Physics
from vsd_study import start as start_mod

# The law every trial runs: the compiled one (its own numpy reference when the extension is not
# built); bench/bench_study.py swaps in vsd_controller.law.VsdLaw, the reference, to measure the
# ratio in the same run. Both give the same table to rounding (tests/test_study_demo.py).
LAW = FastLaw

QDOT_RUNAWAY = 100.0     # rad/s: a joint faster than this is a runaway (the arm's moves: < 10)

# metric group -> columns (units in the names). Multi-segment scenarios: the worst segment.
METRIC_COLUMNS = {
    'settling_time': ('ts_position_s', 'ts_orientation_s', 'ts_both_s'),
    'overshoot': ('overshoot_position_pct', 'overshoot_orientation_pct'),
    'final_error': ('final_position_m', 'final_orientation_deg'),
    'peak_torque': ('peak_torque_Nm', 'peak_torque_ratio'),
    'saturation': ('saturated_fraction',),
    'energy': ('energy_max_rise_J', 'energy_never_rises'),
}
INPUT_COLUMNS = ('kp', 'cp', 'ko', 'co', 'c0')
NORMAL_COLUMNS = ('m_p', 'I_o', 'omega_p', 'omega_o', 'ratio', 'zeta_p', 'zeta_o', 'zeta_p_c0',
                  'zeta_o_c0', 'zeta_p_total', 'zeta_o_total', 'self_motion_deg', 'arm_angle_deg')


def metric_columns(groups):
    return [c for g in groups for c in METRIC_COLUMNS[g]]


def columns(study):
    """The table's columns, in order, for ``study``."""
    point = [f'p_{n}' for n in study.parameter_names]
    return (['key', 'trial', 'scenario', 'status', 'reason'] + point + list(INPUT_COLUMNS)
            + list(NORMAL_COLUMNS) + list(joint_columns(study)) + metric_columns(study.metrics)
            + ['sim_s', 'wall_s'] + list(RUN_COLUMNS))


def joint_columns(study):
    """``q0_1 .. q0_n``: the start joints (rad) of the study's arm."""
    return tuple(f'q0_{i}' for i in range(1, study.n_joints + 1))


# Where a trial ran (the Ray node's id; empty in this process): not a number of the trial.
RUN_COLUMNS = ('node',)


# ---- per-process caches (a worker runs many trials of one study) ------------------------------
_MODELS = {}


def _model(study):
    """The study's compiled MjModel (read-only, shared by the trials of a process; it travels
    with the study, so a Ray node reads no arm file)."""
    return _MODELS.setdefault(study.arm_sha256, study.model)


def setpoints(scenario):
    return [runner.Setpoint.from_zxy_deg(t, p, o) for t, p, o in scenario.setpoints]


def start_joints(arm_model, scenario, angle_deg=0.0):
    """Start joints (rad) of ``scenario``: its joint angles, or its pose by IK turned by
    ``angle_deg`` along the self-motion (0 = the sim's IK solution)."""
    if scenario.start_joints is not None:
        return np.array(scenario.start_joints, dtype=float)
    R = quaternion.to_matrix(euler.zxy_to_quaternion(np.radians(scenario.start_zxy_deg)))
    return start_mod.start_configuration(arm_model, scenario.start_position, R, angle_deg)


def check_scenarios(study):
    """Every scenario's start is reachable and the first set-points are finite (before any trial)."""
    from vsd_study.spec import StudyError
    arm_model = ArmModel(model=_model(study))
    reach = study.reach                 # None: not a spherical shoulder, no reach sphere to check
    for s in study.scenarios:
        try:
            start_joints(arm_model, s)
        except (IKError, ValueError) as exc:
            raise StudyError(f'{study.path}: scenario {s.name!r}: start unreachable ({exc})') from None
        for t, p, o in s.setpoints:
            if reach is not None and not reach.contains(p):
                raise StudyError(f'{study.path}: scenario {s.name!r}: set-point at t = {t:g} s, '
                                 f'{list(p)} m, is out of the arm\'s reach')


def normalisation(arm_model, q, x_d, xi_d, c0):
    """Effective mass m_p (kg) along the first position step and inertia I_o (kg m^2) about
    the first rotation axis at ``q``, and C0's damping shares (N s/m, N m s) there."""
    arm_model.update(q)
    J, H = arm_model.J.copy(), arm_model.H.copy()
    x0, R0 = arm_model.x.copy(), arm_model.R.copy()
    Hinv_JT = np.linalg.solve(H, J.T)                     # H^-1 J^T (7, 6)
    mobility = J @ Hinv_JT                                # Lambda^-1 = J H^-1 J^T
    step = x_d - x0
    if np.linalg.norm(step) > 1e-9:
        u_p = step / np.linalg.norm(step)
    else:                                                 # no position step: mean over directions
        u_p = None
    r = R0 @ quaternion.rotation_vector(quaternion.error(quaternion.from_matrix(R0), xi_d))
    u_o = r / np.linalg.norm(r) if np.linalg.norm(r) > 1e-9 else None

    def along(u, rows):
        block = mobility[rows, rows]
        if u is None:
            return 3.0 / float(np.trace(block)), None
        return 1.0 / float(u @ block @ u), u

    m_p, u_p = along(u_p, slice(0, 3))
    I_o, u_o = along(u_o, slice(3, 6))
    C0 = np.diag(np.asarray(c0, dtype=float))

    def c0_share(mass, u, rows):
        V = Hinv_JT[:, rows] if u is None else Hinv_JT[:, rows] @ u[:, None]
        return mass * mass * float(np.trace(V.T @ C0 @ V)) / (3.0 if u is None else 1.0)

    return {'m_p': m_p, 'I_o': I_o, 'c0_p': c0_share(m_p, u_p, slice(0, 3)),
            'c0_o': c0_share(I_o, u_o, slice(3, 6))}


def resolve_gains(point, base, norm):
    """``(kp, cp, ko, co, c0)`` from a trial point: raw gains as given, normalised ones through
    the effective mass and inertia ``norm``; what the point does not set comes from ``base``.
    Order: stiffnesses (kp | omega_p | ratio * omega_o; ko | omega_o | omega_p / ratio), then the
    dampings (cp | zeta_p; co | zeta_o), then c0."""
    m_p, I_o = norm['m_p'], norm['I_o']
    if 'kp' in point:
        kp = point['kp']
    elif 'omega_p' in point:
        kp = m_p * point['omega_p'] ** 2
    else:
        kp = None
    if 'ko' in point:
        ko = point['ko']
    elif 'omega_o' in point:
        ko = I_o * point['omega_o'] ** 2
    else:
        ko = None
    if 'ratio' in point:
        if kp is None:
            omega_o = math.sqrt((ko if ko is not None else base['ko']) / I_o)
            kp = m_p * (point['ratio'] * omega_o) ** 2
        elif ko is None:
            ko = I_o * (math.sqrt(kp / m_p) / point['ratio']) ** 2
    kp = base['kp'] if kp is None else kp
    ko = base['ko'] if ko is None else ko
    cp = point['cp'] if 'cp' in point else (2.0 * point['zeta_p'] * math.sqrt(kp * m_p)
                                            if 'zeta_p' in point else base['cp'])
    co = point['co'] if 'co' in point else (2.0 * point['zeta_o'] * math.sqrt(ko * I_o)
                                            if 'zeta_o' in point else base['co'])
    c0 = [point['c0']] * len(base['c0']) if 'c0' in point else list(base['c0'])
    return float(kp), float(cp), float(ko), float(co), c0


def _metrics(result, groups, limits):
    """Metric columns of a run (worst segment), via vsd_bag.metrics as for a recorded bag."""
    segs = []
    for i in range(len(result.setpoints)):
        sl = np.flatnonzero(result.segment == i)
        if sl.size < 2:
            continue
        sp = result.setpoints[i]
        segs.append(bag_metrics.segment_metrics(
            result.t[sl], result.x[sl], result.xi[sl], np.asarray(sp.x_d, dtype=float),
            quaternion.normalize(sp.xi_d), energy=result.E[sl], dissipation=result.D[sl],
            tau=result.tau[sl]))
    row = {}
    inf = math.inf

    def worst(values):
        return max(inf if v is None else v for v in values)

    if 'settling_time' in groups:
        for ch, col in (('position', 'ts_position_s'), ('orientation', 'ts_orientation_s'),
                        ('both', 'ts_both_s')):
            row[col] = worst(s['settling_time_s'][ch] for s in segs)
    if 'overshoot' in groups:
        for ch in ('position', 'orientation'):
            row[f'overshoot_{ch}_pct'] = max((s['overshoot'][ch] or {'percent': 0.0})['percent'] for s in segs)
    if 'final_error' in groups:
        row['final_position_m'] = segs[-1]['final_error']['position_m']
        row['final_orientation_deg'] = segs[-1]['final_error']['orientation_deg']
    if 'peak_torque' in groups:
        # What the law asked for before the clamp: the sum of its terms (Eq. 22).
        wanted = (result.tau_position + result.tau_orientation + result.tau_damping
                  + result.tau_gravity + result.tau_posture)
        peak = np.abs(wanted).max(axis=0)
        row['peak_torque_Nm'] = float(peak.max())
        row['peak_torque_ratio'] = float((peak / limits).max())
    if 'saturation' in groups:
        row['saturated_fraction'] = float(result.saturated.mean())
    if 'energy' in groups:
        row['energy_max_rise_J'] = max(s['energy']['max_rise_J'] for s in segs)
        row['energy_never_rises'] = all(s['energy']['never_rises'] for s in segs)
    return row


def _diverged(result, physics):
    """The reason a finished run counts as diverged, or None."""
    if physics.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0:
        back = np.flatnonzero(np.diff(result.t) <= 0.0)   # MuJoCo resets time with the state
        at = f' at t = {result.t[back[0]]:.3f} s' if back.size else ''
        return f'diverged: MuJoCo found NaN/Inf or a huge acceleration{at} (unstable) and reset the simulation'
    speed = np.abs(result.qdot).max(axis=1)
    fast = np.flatnonzero(~np.isfinite(speed) | (speed > QDOT_RUNAWAY))
    if fast.size:
        k = int(fast[0])
        return f'diverged: runaway, |qdot| = {speed[k]:.3g} rad/s > {QDOT_RUNAWAY:g} at t = {result.t[k]:.3f} s'
    return None


def run_trial(study, scenario, point, index=0):
    """Run one trial; returns its table row (dict of :func:`columns`). Never raises for a
    trial's own failure (IK, self-motion, divergence): the row has status 'failed' and the reason."""
    from vsd_study.spec import trial_key
    t0 = time.perf_counter()
    base = study.base_params
    row = {c: None for c in columns(study)}
    row.update(key=trial_key(study, scenario, point), trial=index, scenario=scenario.name,
               status='ok', reason='')
    for n in study.parameter_names:
        row[f'p_{n}'] = float(point[n])
    try:
        mj_model = _model(study)
        kin = ArmModel(model=mj_model)
        sps = setpoints(scenario)
        q0 = start_joints(kin, scenario, point.get('self_motion_deg', 0.0))
        norm = normalisation(kin, q0, sps[0].x_d, sps[0].xi_d, base['c0'])
        kp, cp, ko, co, c0 = resolve_gains(point, base, norm)
        norm = normalisation(kin, q0, sps[0].x_d, sps[0].xi_d, c0)
        omega_p, omega_o = math.sqrt(kp / norm['m_p']), math.sqrt(ko / norm['I_o'])
        zp, zo = cp / (2 * math.sqrt(kp * norm['m_p'])), co / (2 * math.sqrt(ko * norm['I_o']))
        zp0 = norm['c0_p'] / (2 * math.sqrt(kp * norm['m_p']))
        zo0 = norm['c0_o'] / (2 * math.sqrt(ko * norm['I_o']))
        row.update(kp=kp, cp=cp, ko=ko, co=co, c0=float(np.mean(c0)), m_p=norm['m_p'], I_o=norm['I_o'],
                   omega_p=omega_p, omega_o=omega_o, ratio=omega_p / omega_o, zeta_p=zp, zeta_o=zo,
                   zeta_p_c0=zp0, zeta_o_c0=zo0, zeta_p_total=zp + zp0, zeta_o_total=zo + zo0)
        if scenario.start_joints is None:
            q_ref = start_joints(kin, scenario, 0.0)
            angle = point.get('self_motion_deg', 0.0)
            if angle and start_mod.is_srs(kin):           # the elbow's angle, measured back
                angle = start_mod.self_motion_deg(kin, q0, q_ref)
            row['self_motion_deg'] = float(angle)         # else the arc length walked (start.py)
            row['arm_angle_deg'] = start_mod.arm_angle_deg(kin, q0)
        row.update({c: float(v) for c, v in zip(joint_columns(study), q0)})
        gains, options = config_from_parameters(
            {**{k: v for k, v in base.items() if k not in INPUT_COLUMNS},
             'kp': kp, 'cp': cp, 'ko': ko, 'co': co, 'c0': c0})
        law = LAW(ArmModel(model=mj_model), gains, options)
        physics = Physics(model=mj_model)                 # fresh MjData: no warm start carried over
        # MuJoCo's warnings go into the reason instead of MUJOCO_LOG.TXT in the working directory.
        warnings = []
        previous = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(warnings.append)
        try:
            result = runner.run(sps, study.duration, law=law, physics=physics, q0=q0)
        finally:
            mujoco.set_mju_user_warning(previous)
        row['sim_s'] = float(result.t[-1])
        reason = _diverged(result, physics)
        if reason and warnings:
            reason += f' (MuJoCo: {warnings[0].strip()})'
        if reason:
            row.update(status='failed', reason=reason)
        else:
            row.update(_metrics(result, study.metrics, law.effort_limits))
    except start_mod.SelfMotionError as exc:
        row.update(status='failed', reason=f'start configuration: {exc}')
    except IKError as exc:
        row.update(status='failed', reason=f'start configuration: {exc}')
    except ValueError as exc:                             # the law refuses a non-finite state
        row.update(status='failed', reason=f'diverged: {exc}'[:300])
    row['wall_s'] = time.perf_counter() - t0
    return row

