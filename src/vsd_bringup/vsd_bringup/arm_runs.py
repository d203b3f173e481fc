"""The demo's runs on the shipped arms (config/arms): the paper's two experiments on each, as
ordinary entries of the run plan (`vsd_bringup.runs.load_plan` adds them), each self-contained:
its parameter files and every override (the arm, its gains, the goal sequence) in the entry.

The set-points are placed in each arm's workspace by one rule from its `home` pose (x_h, R_h,
base frame; ZYX angles (yaw_h, pitch_h, roll_h) of R_h):

- fig2 (one set-point, the paper's Fig. 2 change): x_h + (0.1, 0, 0.2) m, the hand turned
  -55 deg about the base y axis (config/arms/README.md: tips the tool away from the base);
- fig4_5 (four set-points 6 s apart, the paper's Fig. 4/5): the paper's positions relative to
  its first, from home: x_h + (0, 0, 0), (-0.05, -0.04, -0.05), (0, 0.01, 0.05),
  (-0.05, -0.01, 0) m, and the hand's ZYX pitch set to the paper's 30, 60, 85 and 120 deg with
  yaw_h and roll_h kept, R = Rz(yaw_h) Ry(pitch) Rx(roll_h): the last crosses the Euler
  singularity at pitch 90 deg, as in the paper. (The fig2 move added to these took the iiwa's
  first set-point out of its reach: elbow stretched, IK 4.8 cm short.)

The arm runs start at rest at `home` (sim initial_state home) and use the arm file's
`controller` gains (config/arms/<arm>.yaml; the law's defaults where it has none): the
recommended gains of that arm's gain study (config/study_<arm>.yaml, docs/study/<arm>/).
"""
from __future__ import annotations

import copy
import math

import numpy as np

FIG2_MOVE = (0.1, 0.0, 0.2)            # m, base frame
FIG2_TURN_DEG = -55.0                  # about the base y axis
FIG4_5_MOVES = ((0.0, 0.0, 0.0), (-0.05, -0.04, -0.05), (0.0, 0.01, 0.05), (-0.05, -0.01, 0.0))
FIG4_5_PITCH_DEG = (30.0, 60.0, 85.0, 120.0)
SEGMENT = 6.0                          # s between two fig4_5 set-points (as the paper's)
RULE = ('from the arm\'s home pose: fig2 = +0.1 m x, +0.2 m z, the hand turned -55 deg about the base y '
        'axis; fig4_5 = four set-points every {segment:g} s at home + (0, 0, 0), (-0.05, -0.04, -0.05), '
        '(0, 0.01, 0.05), (-0.05, -0.01, 0) m (the paper\'s moves relative to its first) with the ZYX pitch '
        '30, 60, 85, 120 deg (yaw and roll of home kept: the last crosses the Euler singularity); the arm '
        'file\'s gains')


def _ry(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array(((c, 0.0, s), (0.0, 1.0, 0.0), (-s, 0.0, c)))


def home_pose(arm):
    """(x (3,) m, R (3, 3)) of the end effector at the shipped arm's home, base frame."""
    from vsd_core import description
    from vsd_core.kinematics import ArmModel
    a = description.node_arm({'arm': arm})
    return ArmModel(model=a.model).forward(a.home)


def setpoints(arm, kind, segment=SEGMENT):
    """[(t s, x (3,) m, R (3, 3))] of the rule (module docstring) for `arm`; `kind` fig2 or fig4_5."""
    from vsd_core import euler
    x_h, R_h = home_pose(arm)
    if kind == 'fig2':
        return [(0.0, x_h + FIG2_MOVE, _ry(FIG2_TURN_DEG) @ R_h)]
    if kind != 'fig4_5':
        raise ValueError(f"arm run setpoints must be fig2 or fig4_5, got {kind!r}")
    yaw, _, roll = euler.matrix_to_zyx(R_h)
    return [(segment * k, x_h + dx, euler.zyx_to_matrix((yaw, math.radians(p), roll)))
            for k, (dx, p) in enumerate(zip(FIG4_5_MOVES, FIG4_5_PITCH_DEG))]


def _goal_sequence(points):
    """The goal node's sequence parameters for [(t, x, R)] (orientations as ZXY deg, checked to
    give R back)."""
    from vsd_core import euler
    times, positions, angles = [], [], []
    for t, x, R in points:
        zxy = euler.matrix_to_zxy(R)
        if np.max(np.abs(euler.zxy_to_matrix(zxy) - R)) > 1e-9:
            raise ValueError(f'set-point at t = {t} s: its orientation has no exact ZXY angles')
        times.append(float(t))
        positions += [round(float(v), 12) for v in x]
        angles += [round(float(v), 12) for v in np.degrees(zxy)]
    return {'sequence_times': times, 'sequence_positions': positions,
            'sequence_orientations_zxy_deg': angles}


def expand(templates, arms=None):
    """The plan entries of `templates` (config/demo.yaml `arm_runs`: experiment, what, params,
    overrides, duration, setpoints) for every shipped arm (or `arms`), named
    `<arm>-<experiment>`, with the arm, its gains and its set-points in the overrides."""
    from vsd_core import description
    arms = description.shipped_arms() if arms is None else arms
    out = []
    for arm in arms:
        gains = description.arm_config(arm).get('controller') or {}
        for tpl in templates or ():
            run = {'name': f"{arm}-{tpl['experiment']}", 'arm': arm, 'setpoints': tpl['setpoints'],
                   'rule': RULE.format(segment=SEGMENT),
                   'what': f"{tpl['what']} on the {arm}", 'params': list(tpl.get('params', ['vsd.yaml'])),
                   'duration': float(tpl['duration'])}
            overrides = copy.deepcopy(tpl.get('overrides') or {})
            for node in ('sim', 'controller', 'goal'):
                overrides.setdefault(node, {})['arm'] = arm
            overrides['sim'].setdefault('initial_state', 'home')
            overrides['controller'] = {**gains, 'wait_for_setpoint': True, **overrides['controller']}
            overrides['goal'].update(_goal_sequence(setpoints(arm, tpl['setpoints'])))
            run['overrides'] = overrides
            out.append(run)
    return out


# ---- the report's rows -------------------------------------------------------------------------
POSITION_CONVERGED = 1e-3      # m, as the claims (vsd_bringup.claims)
ORIENTATION_CONVERGED = 0.1    # deg


def arm_of(name):
    """The shipped arm an arm run's name starts with (`<arm>-...`), else None."""
    from vsd_core import description
    return next((a for a in description.shipped_arms() if name.startswith(f'{a}-')), None)


def report_rows(results):
    """One row (dict) per arm run of `results` ({name: {'run': analyze.Run, ...}}): converged
    segments, the longest settling time, the largest overshoot, the peak applied torque against
    the arm's limits, the saturated fraction and whether E ever rose."""
    from vsd_core import description
    rows = []
    for name, r in results.items():
        arm = arm_of(name)
        if arm is None:
            continue
        run = r['run']
        segs = run.segments
        limits = np.asarray(description.node_arm({'arm': arm}).effort_limit)
        effort = run.js_effort if run.js_effort is not None and len(run.js_effort) else run.tau
        ratio = np.max(np.abs(effort), axis=0) / limits
        settle = [s['settling_time_s']['both'] for s in segs]
        over = [(s['overshoot'][k] or {}).get('percent', 0.0) for s in segs for k in ('position', 'orientation')]
        converged = [s['final_error']['position_m'] < POSITION_CONVERGED
                     and s['final_error']['orientation_deg'] < ORIENTATION_CONVERGED for s in segs]
        rows.append({
            'arm': arm, 'run': name, 'mode': run.mode,
            'converged': f'{sum(converged)} of {len(segs)}',
            'settling_s': None if any(t is None for t in settle) else max(settle),
            'overshoot_pct': max(over) if over else 0.0,
            'peak_torque_ratio': float(ratio.max()), 'peak_joint': int(np.argmax(ratio)) + 1,
            'saturated_pct': 100.0 * float(np.mean(run.saturated)),
            'energy_never_rises': all(s['energy']['never_rises'] for s in segs),
            'final': [(s['final_error']['position_m'], s['final_error']['orientation_deg']) for s in segs],
        })
    return rows


def report_lines(results):
    """The report's section on the shipped arms (markdown lines; none without arm runs)."""
    rows = report_rows(results)
    if not rows:
        return []
    out = ['## Shipped arms', '',
           "The paper's two experiments on each arm of config/arms, through the same nodes (`arm:=<name>`). "
           'Set-points by one rule, ' + RULE.format(segment=SEGMENT) + '. Converged: the segment ends within '
           f'{1e3 * POSITION_CONVERGED:g} mm and {ORIENTATION_CONVERGED:g} deg; settling: the longest of the '
           'segments (2 % band, at least 1 mm / 0.1 deg); peak torque: the largest applied |tau| over the '
           "arm's effort limit (joint); E: the law's energy never rises within a segment (for the Euler "
           "runs E has the baseline's own potential, outside the paper's claim).", '',
           '| arm | run | error | converged | settling | overshoot | peak torque / limit | saturated | E never rises | final errors per segment |',
           '| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |']
    for r in rows:
        final = '; '.join(f'{p:.1e} m, {o:.3f} deg' for p, o in r['final'])
        settle = '-' if r['settling_s'] is None else f"{r['settling_s']:.2f} s"
        out.append(f"| {r['arm']} | {r['run']} | {r['mode']} | {r['converged']} | {settle} | "
                   f"{r['overshoot_pct']:.2f} % | {r['peak_torque_ratio']:.2f} (joint {r['peak_joint']}) | "
                   f"{r['saturated_pct']:.1f} % | {'yes' if r['energy_never_rises'] else 'no'} | {final} |")
    from vsd_study import verdict
    return out + [''] + verdict.arm_study_lines(sorted({r['arm'] for r in rows}))
