"""The arm description and its MuJoCo model: loads, names, limits, steps cleanly, and
its kinematics equal an independent numpy DH implementation."""

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from vsd_core import arm, dh


@pytest.fixture(scope="module")
def desc():
    return arm.load_description()


@pytest.fixture(scope="module")
def model(desc):
    return arm.build_model(desc)


def test_description_is_table_1(desc):
    h = math.pi / 2
    table1 = [(h, 0.2, 0, h), (-h, 0, 0, h), (h, 0.3, 0, -h), (0, 0, 0, h),
              (0, 0.3, 0, -h), (-h, 0, 0, -h), (0, 0, 0.155, 0)]
    np.testing.assert_allclose(desc.dh, table1, atol=1e-15)
    assert desc.timestep == 0.001 and desc.integrator == "implicitfast"
    np.testing.assert_array_equal(desc.gravity, [0.0, 0.0, -9.81])
    assert not desc.dh.flags.writeable


def test_model_names_and_structure(model, desc):
    assert model.nq == model.nv == model.nu == 7
    assert [model.joint(i).name for i in range(7)] == list(arm.JOINT_NAMES)
    assert [model.actuator(i).name for i in range(7)] == list(arm.JOINT_NAMES)
    assert model.site(arm.EE_SITE).id >= 0
    assert model.body(arm.BASE_FRAME).id == 1
    key = model.key(arm.HOME_KEY)
    np.testing.assert_allclose(key.qpos, desc.home)
    assert np.all(model.jnt_type == mujoco.mjtJoint.mjJNT_HINGE)
    np.testing.assert_allclose(model.jnt_range, desc.joint_range)
    np.testing.assert_allclose(model.dof_armature, desc.armature)
    np.testing.assert_allclose(model.body_mass[2:], desc.link_mass)
    np.testing.assert_allclose(model.body_inertia[2:], desc.link_inertia)
    np.testing.assert_allclose(model.actuator_gear[:, 0], 1.0)
    np.testing.assert_allclose(model.actuator_forcerange[:, 1], desc.effort_limit)
    np.testing.assert_allclose(model.actuator_ctrlrange[:, 0], -desc.effort_limit)
    assert model.opt.timestep == 0.001
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    # The energy check relies on C0 being the only joint-space dissipation.
    assert np.all(model.dof_damping == 0.0) and np.all(model.dof_frictionloss == 0.0)
    assert np.all(model.jnt_stiffness == 0.0)
    assert np.all(model.geom_contype == 0) and np.all(model.geom_conaffinity == 0)


def test_home_is_bent_and_inside_the_limits(model, desc):
    lo, hi = desc.joint_range.T
    assert np.all(desc.home > lo) and np.all(desc.home < hi)
    assert abs(desc.home[3]) > math.radians(20)  # elbow bent: not the stretched singular arm
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, model.key(arm.HOME_KEY).id)
    mujoco.mj_forward(model, d)
    J = np.zeros((6, 7))
    mujoco.mj_jacSite(model, d, J[:3], J[3:], model.site(arm.EE_SITE).id)
    assert np.linalg.svd(J, compute_uv=False)[-1] > 0.05


def test_steps_without_warnings_holding_gravity(model):
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, model.key(arm.HOME_KEY).id)
    g = np.zeros(7)
    for _ in range(1000):
        mujoco.mj_forward(model, d)
        mujoco.mj_rne(model, d, 0, g)
        d.ctrl[:] = g - 0.5 * d.qvel
        mujoco.mj_step(model, d)
    assert all(w.number == 0 for w in d.warning)
    np.testing.assert_allclose(d.qpos, model.key(arm.HOME_KEY).qpos, atol=1e-6)
    assert np.all(np.isfinite(d.qacc))


def test_effort_limits_exceed_static_gravity_everywhere(model, desc):
    rng = np.random.default_rng(3)
    d = mujoco.MjData(model)
    g = np.zeros(7)
    worst = np.zeros(7)
    for _ in range(500):
        d.qpos[:] = rng.uniform(desc.joint_range[:, 0], desc.joint_range[:, 1])
        mujoco.mj_forward(model, d)
        mujoco.mj_rne(model, d, 0, g)
        worst = np.maximum(worst, np.abs(g))
    assert np.all(desc.effort_limit > 3.0 * worst)


def test_mujoco_site_pose_and_jacobian_equal_dh(model, desc):
    rng = np.random.default_rng(2024)
    d = mujoco.MjData(model)
    site = model.site(arm.EE_SITE).id
    J = np.zeros((6, 7))
    for _ in range(200):
        q = rng.uniform(-math.pi, math.pi, 7)
        d.qpos[:] = q
        mujoco.mj_kinematics(model, d)
        mujoco.mj_comPos(model, d)
        mujoco.mj_jacSite(model, d, J[:3], J[3:], site)
        x, R = dh.forward(desc.dh, q)
        np.testing.assert_allclose(d.site_xpos[site], x, atol=1e-9)
        np.testing.assert_allclose(d.site_xmat[site].reshape(3, 3), R, atol=1e-9)
        np.testing.assert_allclose(J, dh.jacobian(desc.dh, q), atol=1e-9)


def test_dh_jacobian_equals_finite_differences(desc):
    rng = np.random.default_rng(5)
    h = 1e-6
    for _ in range(20):
        q = rng.uniform(-math.pi, math.pi, 7)
        J = dh.jacobian(desc.dh, q)
        _, R = dh.forward(desc.dh, q)
        for i in range(7):
            dq = np.zeros(7)
            dq[i] = h
            xp, Rp = dh.forward(desc.dh, q + dq)
            xm, Rm = dh.forward(desc.dh, q - dq)
            np.testing.assert_allclose((xp - xm) / (2 * h), J[:3, i], atol=1e-8)
            W = (Rp - Rm) / (2 * h) @ R.T
            np.testing.assert_allclose([W[2, 1], W[0, 2], W[1, 0]], J[3:, i], atol=1e-8)


def test_reach_sphere(desc):
    reach = arm.reach(desc)
    np.testing.assert_array_equal(reach.centre, [0.0, 0.0, 0.2])
    assert reach.radius == pytest.approx(0.755)
    assert reach.contains((0.35, -0.31, 0.3))
    assert not reach.contains((0.0, -0.8, 0.2))
    rng = np.random.default_rng(8)
    for _ in range(200):
        x, _ = dh.forward(desc.dh, rng.uniform(-math.pi, math.pi, 7))
        assert reach.contains(x)


def test_load_description_from_env(monkeypatch, tmp_path, desc):
    path = tmp_path / "arm.yaml"
    path.write_text(open(desc.source, encoding="utf-8").read().replace("timestep: 0.001", "timestep: 0.002"))
    monkeypatch.setenv(arm.ENV_DESCRIPTION, str(path))
    assert arm.load_description().timestep == 0.002
    monkeypatch.delenv(arm.ENV_DESCRIPTION)
    assert arm.load_description().timestep == 0.001
    assert (arm.default_config_dir() / "arm.yaml").is_file()


@pytest.mark.parametrize("change", [
    {"link_mass": np.array([0.5, 0.5, -2.0, 0.5, 1.5, 0.3, 0.5])},
    {"effort_limit": np.zeros(7)},
    {"home": np.full(7, 10.0)},
    {"timestep": 0.0},
    {"integrator": "verlet"},
    {"gravity": np.array([0.0, np.nan, -9.81])},
    {"armature": np.zeros(6)},
])
def test_description_validation(desc, change):
    with pytest.raises(ValueError):
        dataclasses.replace(desc, **change)


def test_malformed_file_is_a_clear_error(tmp_path):
    path = tmp_path / "arm.yaml"
    path.write_text("dh: []\n")
    with pytest.raises(ValueError, match="malformed"):
        arm.load_description(path)


def test_joint_order_maps_any_permutation_and_rejects_the_rest():
    order = arm.JointOrder()
    names = list(arm.JOINT_NAMES)
    assert order.index(names) is None                       # in order: nothing to apply
    shuffled = names[::-1]
    values = np.arange(7.0)[::-1]                           # value i belongs to joint(i + 1)
    index = order.index(shuffled)
    np.testing.assert_array_equal(values[index], np.arange(7.0))
    assert order.index(list(shuffled)) is index             # cached for the same order
    assert order.index(names) is None
    for bad in (names[:6], names[:6] + ['joint1'], names + ['gripper'], [f'j{i}' for i in range(7)]):
        with pytest.raises(ValueError, match='do not match'):
            order.index(bad)
    assert order.index(names) is None                       # a rejected list left no trace
