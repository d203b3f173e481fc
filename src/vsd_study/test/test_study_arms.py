"""Studies of every arm the nodes take: a shipped arm by name or by its file, a URDF with
base_link / end_effector_link / joint_armature; the normalisation from that arm's
operational-space inertia (checked against MuJoCo's own J and H); the start's self-motion of an
S-R-S arm whose frames are not at S, E, W (the iiwa14) and of arms that are not S-R-S (the Panda,
the Gen3: the null space of J)."""
import math
import pickle

import mujoco
import numpy as np
import pytest
import yaml

from vsd_core import description, euler
from vsd_core.kinematics import ArmModel
from vsd_study import spec, start, trial


def _pose_scenario(arm):
    """The demo's fig2 rule on ``arm`` (vsd_bringup.arm_runs): from home, +0.1 m x, +0.2 m z,
    the hand turned -55 deg about the base y axis."""
    a = description.node_arm({'arm': arm})
    x, R = ArmModel(model=a.model).forward(a.home)
    c, s = math.cos(math.radians(-55.0)), math.sin(math.radians(-55.0))
    Rd = np.array(((c, 0.0, s), (0.0, 1.0, 0.0), (-s, 0.0, c))) @ R
    return {'name': f'{arm}_fig2',
            'start': {'position': [float(v) for v in x],
                      'orientation_zxy_deg': [float(v) for v in np.degrees(euler.matrix_to_zxy(R))]},
            'setpoints': [{'t': 0.0, 'position': [float(v) for v in x + (0.1, 0.0, 0.2)],
                           'orientation_zxy_deg': [float(v) for v in np.degrees(euler.matrix_to_zxy(Rd))]}]}


def _study(tmp_path, arm, name='s', **extra):
    arm_name = arm if isinstance(arm, str) and arm in description.shipped_arms() else 'panda'
    doc = {'name': name, 'arm': arm, 'scenarios': [_pose_scenario(arm_name)], 'duration': 0.3,
           'parameters': {'zeta_p': {'values': [0.9]}}, 'sampler': {'kind': 'grid'}}
    doc.update(extra)
    path = tmp_path / f'{name}.yaml'
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return spec.load_study(path)


def test_a_shipped_arm_by_name_and_by_file_is_the_same_study(tmp_path):
    by_name = _study(tmp_path, 'panda', 'a')
    by_file = _study(tmp_path, str(description.arms_dir() / 'panda.yaml'), 'b')
    assert by_name.arm_sha256 == by_file.arm_sha256 and by_name.n_joints == 7
    assert by_name.base_params['kp'] == description.arm_config('panda')['controller']['kp']   # the arm's gains
    assert by_name.base_params['effort_limits'] == [87.0] * 4 + [12.0] * 3                   # the arm's limits
    sc, p = by_name.scenarios[0], by_name.points()[0]
    a, b = trial.run_trial(by_name, sc, p), trial.run_trial(by_file, sc, p)
    assert a['status'] == 'ok', a['reason']
    assert {k: v for k, v in a.items() if k != 'wall_s'} == {k: v for k, v in b.items() if k != 'wall_s'}


def test_a_urdf_with_its_links_and_armature(tmp_path):
    """A URDF has no home: the scenario starts from joint angles (the Panda's ready pose)."""
    urdf = description.arm_config('panda')['description']
    scenario = {**_pose_scenario('panda'), 'start': {'joints_deg': description.arm_config('panda')['home_deg']}}
    arm = {'robot_description_file': urdf, 'base_link': 'panda_link0', 'end_effector_link': 'panda_link8'}
    s = _study(tmp_path, {**arm, 'joint_armature': 0.05}, 'u', scenarios=[scenario])
    assert np.allclose(s.model.dof_armature, 0.05) and s.n_joints == 7
    other = _study(tmp_path, {**arm, 'joint_armature': 0.1}, 'v', scenarios=[scenario])
    assert other.arm_sha256 != s.arm_sha256          # the armature is part of every trial's key
    row = trial.run_trial(s, s.scenarios[0], s.points()[0])
    assert row['status'] == 'ok', row['reason']


@pytest.mark.parametrize('arm', ['panda', 'iiwa14', 'gen3'])
def test_normalisation_is_the_arms_operational_space_inertia(tmp_path, arm):
    """m_p and I_o of a trial's row are 1 / (u^T [J H^-1 J^T] u) with J and H from MuJoCo at the
    row's start joints, u the first step's direction / rotation axis; the row's zeta and omega
    follow from them and the gains."""
    s = _study(tmp_path, arm, arm, parameters={'omega_p': {'values': [15.0]}, 'zeta_o': {'values': [0.8]}})
    row = trial.run_trial(s, s.scenarios[0], s.points()[0])
    assert row['status'] == 'ok', row['reason']
    m, d = s.model, mujoco.MjData(s.model)
    d.qpos[:] = [row[f'q0_{i}'] for i in range(1, 8)]
    mujoco.mj_forward(m, d)
    H = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, H)
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, 'ee_site')
    Jp, Jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, Jp, Jr, site)
    J = np.vstack((Jp, Jr))
    mobility = J @ np.linalg.solve(H, J.T)
    sp = s.scenarios[0].setpoints[0]
    u_p = np.asarray(sp[1]) - d.site_xpos[site]
    u_p /= np.linalg.norm(u_p)
    R0 = d.site_xmat[site].reshape(3, 3)
    Rd = euler.zxy_to_matrix(np.radians(sp[2]))
    w = Rd @ R0.T                                         # the rotation from the start to the goal
    axis = np.array((w[2, 1] - w[1, 2], w[0, 2] - w[2, 0], w[1, 0] - w[0, 1]))
    u_o = axis / np.linalg.norm(axis)
    assert row['m_p'] == pytest.approx(1.0 / (u_p @ mobility[:3, :3] @ u_p), rel=1e-9)
    assert row['I_o'] == pytest.approx(1.0 / (u_o @ mobility[3:, 3:] @ u_o), rel=1e-9)
    assert row['omega_p'] == pytest.approx(15.0) and row['zeta_o'] == pytest.approx(0.8)
    assert row['kp'] == pytest.approx(row['m_p'] * 15.0 ** 2)


def _arm_model(arm):
    a = description.node_arm({'arm': arm})
    km = ArmModel(model=a.model)
    x, R = km.forward(a.home)
    return km, x, R


@pytest.mark.parametrize('arm', ['panda', 'gen3'])
def test_self_motion_of_an_arm_that_is_not_srs_walks_the_null_space(arm):
    """Not S-R-S: self_motion_deg is the joint-space arc length along the null space of J from
    the IK solution, positive where the null direction's largest component grows; every
    configuration holds the start pose, +s and -s go opposite ways, 30 lies on the way to 60."""
    km, x, R = _arm_model(arm)
    assert not start.is_srs(km) and start.arm_angle_deg(km, km.home) is None
    q_ref = km.solve_ik(x, R)
    n0 = start.null_space_direction(km, q_ref)
    assert abs(n0).max() == n0.max()                     # the sign convention at the start
    qs = {a: start.start_configuration(km, x, R, a) for a in (-30.0, 30.0, 60.0)}
    for a, q in qs.items():
        xq, Rq = km.forward(q)
        assert np.abs(xq - x).max() < 1e-9 and np.abs(Rq - R).max() < 1e-9, a
        assert np.sign((q - q_ref) @ n0) == np.sign(a)
        # The arc is longer than the chord, and not by much over 30-60 deg of a smooth curve.
        chord = math.degrees(np.linalg.norm(q - q_ref))
        assert 0.8 * abs(a) < chord <= abs(a) * (1 + 1e-9) + start.NULL_STEP_DEG, (a, chord)
    assert math.degrees(np.linalg.norm(qs[60.0] - qs[30.0])) < 31.0 + start.NULL_STEP_DEG
    # Joint 1 allowed only +-10 deg about its start: the walk stops there, with the reason.
    m = pickle.loads(pickle.dumps(km.model))
    m.jnt_range[0] = q_ref[0] + np.radians([-10.0, 10.0])
    narrow = ArmModel(model=m)
    with pytest.raises(start.SelfMotionError, match='outside the joint ranges'):
        start.start_configuration(narrow, x, R, 60.0)


def test_self_motion_of_the_iiwa_turns_the_elbow_about_the_shoulder_wrist_line():
    """The iiwa14 is S-R-S, but its URDF frames are not at S, E, W: the axes' meeting points
    and joint 4's anchor give the elbow circle; the angle measured back is the one asked."""
    km, x, R = _arm_model('iiwa14')
    assert start.is_srs(km)
    q_ref = km.solve_ik(x, R)
    for a in (-60.0, 30.0, 90.0):
        q = start.start_configuration(km, x, R, a)
        xq, Rq = km.forward(q)
        assert np.abs(xq - x).max() < 1e-9 and np.abs(Rq - R).max() < 1e-9
        assert start.self_motion_deg(km, q, q_ref) == pytest.approx(a, abs=1e-6)
    with pytest.raises(start.SelfMotionError, match='outside the joint ranges'):
        start.start_configuration(km, x, R, 150.0)
