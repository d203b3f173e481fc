"""Quaternion functions against MuJoCo's own (mju_*) on seeded random rotations."""

import math

import mujoco
import numpy as np
import pytest

from vsd_core import quaternion

N = 1000


def _random_quaternions(rng, n):
    xi = rng.normal(size=(n, 4))
    return xi / np.linalg.norm(xi, axis=1, keepdims=True)


def _near_half_turn(rng, n):
    """Unit quaternions of rotations within 1e-6 rad of 180 deg (some exactly 180 deg)."""
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    theta = math.pi - rng.uniform(0.0, 1e-6, size=n)
    theta[: n // 10] = math.pi
    return np.column_stack((np.cos(theta / 2), np.sin(theta / 2)[:, None] * u))


@pytest.fixture(scope="module")
def samples():
    rng = np.random.default_rng(20240531)
    return np.vstack((_random_quaternions(rng, N), _near_half_turn(rng, 300)))


def _mj_mat(xi):
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, xi)
    return mat.reshape(3, 3)


def _same_up_to_sign(a, b, tol):
    return min(np.abs(a - b).max(), np.abs(a + b).max()) <= tol


def test_from_matrix_matches_mujoco_including_half_turns(samples):
    for xi in samples:
        R = _mj_mat(xi)
        ours = quaternion.from_matrix(R)
        ref = np.zeros(4)
        mujoco.mju_mat2Quat(ref, R.reshape(-1))
        assert _same_up_to_sign(ours, ref, 1e-9), (xi, ours, ref)
        assert _same_up_to_sign(ours, xi, 1e-9)
        assert ours[0] >= 0.0
        assert abs(np.linalg.norm(ours) - 1.0) < 1e-12


def test_to_matrix_matches_mujoco(samples):
    for xi in samples[:200]:
        np.testing.assert_allclose(quaternion.to_matrix(xi), _mj_mat(xi), atol=1e-12)


def test_multiply_and_conjugate_match_mujoco(samples):
    rng = np.random.default_rng(7)
    for xi1 in samples:
        xi2 = samples[rng.integers(len(samples))]
        ref = np.zeros(4)
        mujoco.mju_mulQuat(ref, xi1, xi2)
        np.testing.assert_allclose(quaternion.multiply(xi1, xi2), ref, atol=1e-12)
        mujoco.mju_negQuat(ref, xi1)
        np.testing.assert_array_equal(quaternion.conjugate(xi1), ref)


def test_error_eq11_equals_product_eq10_and_is_R_d_transpose_R(samples):
    rng = np.random.default_rng(11)
    for xi in samples:
        xi_d = samples[rng.integers(len(samples))]
        xi_t = quaternion.error(xi_d, xi)
        np.testing.assert_allclose(xi_t, quaternion.multiply(quaternion.conjugate(xi_d), xi), atol=1e-12)
        np.testing.assert_allclose(quaternion.to_matrix(xi_t),
                                   _mj_mat(xi_d).T @ _mj_mat(xi), atol=1e-12)


def test_orientation_error_is_sin_theta_u_against_mju_subQuat(samples):
    rng = np.random.default_rng(13)
    for xi in samples:
        xi_d = samples[rng.integers(len(samples))]
        rotvec = np.zeros(3)
        mujoco.mju_subQuat(rotvec, xi, xi_d)  # xi_d * quat(rotvec) = xi: theta~ u~, desired frame
        theta = np.linalg.norm(rotvec)
        expected = math.sin(theta) * rotvec / theta if theta > 0 else np.zeros(3)
        e_o = quaternion.orientation_error(quaternion.error(xi_d, xi))  # Eq. (15)
        np.testing.assert_allclose(e_o, expected, atol=1e-9)


def test_orientation_error_same_for_both_hemispheres(samples):
    for xi_t in samples:
        np.testing.assert_array_equal(quaternion.orientation_error(xi_t), quaternion.orientation_error(-xi_t))


def test_orientation_error_vanishes_at_zero_and_half_turn():
    assert np.all(quaternion.orientation_error([1.0, 0.0, 0.0, 0.0]) == 0.0)
    assert np.all(quaternion.orientation_error([0.0, 0.0, 1.0, 0.0]) == 0.0)
    e = quaternion.orientation_error(quaternion.from_axis_angle([0, 0, 1], math.radians(90)))
    np.testing.assert_allclose(e, [0.0, 0.0, 1.0], atol=1e-15)


def test_propagation_matrix_is_the_derivative(samples):
    rng = np.random.default_rng(17)
    h = 1e-6
    for xi in samples[:100]:
        omega = rng.normal(size=3)  # angular velocity in the rotated frame
        step = quaternion.from_axis_angle(omega, h * np.linalg.norm(omega))
        xi_dot = (quaternion.multiply(xi, step) - xi) / h
        np.testing.assert_allclose(xi_dot, 0.5 * quaternion.propagation_matrix(xi) @ omega, atol=1e-5)


def test_angle_and_rotation_vector(samples):
    for xi in samples[:300]:
        rotvec = np.zeros(3)
        mujoco.mju_quat2Vel(rotvec, xi, 1.0)
        v = quaternion.rotation_vector(xi)
        # mju_quat2Vel does not flip the hemisphere; the log map is unique for theta < pi.
        if np.linalg.norm(rotvec) < math.pi - 1e-5:
            np.testing.assert_allclose(v, rotvec, atol=1e-9)
        assert quaternion.angle(xi) == pytest.approx(np.linalg.norm(v), abs=1e-12)
        assert quaternion.angle(xi) == pytest.approx(quaternion.angle(-xi), abs=0.0)


def test_geometry_msgs_order_round_trip(samples):
    assert quaternion.to_xyzw([1.0, 0.0, 0.0, 0.0]) == (0.0, 0.0, 0.0, 1.0)
    np.testing.assert_array_equal(quaternion.from_xyzw((0.1, 0.2, 0.3, 0.9)), [0.9, 0.1, 0.2, 0.3])
    for xi in samples[:100]:
        xyzw = quaternion.to_xyzw(xi)
        assert all(isinstance(v, float) for v in xyzw)
        np.testing.assert_array_equal(quaternion.from_xyzw(xyzw), xi)


@pytest.mark.parametrize("bad", [[0, 0, 0, 0], [np.nan, 0, 0, 1], [np.inf, 0, 0, 1], [1, 0, 0]])
def test_normalize_rejects_bad_quaternions(bad):
    with pytest.raises(ValueError):
        quaternion.normalize(bad)


def test_normalize_scales_to_unit():
    np.testing.assert_allclose(quaternion.normalize([2.0, 0.0, 0.0, 0.0]), [1.0, 0.0, 0.0, 0.0])
    xi = quaternion.normalize([1.0, 2.0, 3.0, 4.0])
    assert np.linalg.norm(xi) == pytest.approx(1.0, abs=1e-15)
