"""Closed loop (Physics + VsdLaw, 1 ms zero-order hold): the paper's Fig. 2 move and the
energy balance of Eq. (25b)/(28), set-point switching, and the Euler baseline."""

import math

import numpy as np
import pytest

from vsd_core import arm, euler
from vsd_core.kinematics import ArmModel
from vsd_core.physics import Physics
from vsd_controller import runner
from vsd_controller.law import LawOptions, VsdLaw

START = runner.Setpoint.from_zxy_deg(0.0, (0.25, -0.31, 0.1), (90.0, -30.0, 0.0))
TARGET = runner.Setpoint.from_zxy_deg(0.0, (0.35, -0.31, 0.3), (90.0, 25.0, 0.0))


@pytest.fixture(scope="module")
def desc():
    return arm.load_description()


@pytest.fixture(scope="module")
def fig2(desc):
    return runner.run([TARGET], 5.0, law=VsdLaw(ArmModel(desc)), start_pose=(START.x_d, START.xi_d))


def test_starts_at_the_paper_start_pose_at_rest(fig2):
    np.testing.assert_allclose(fig2.x[0], START.x_d, atol=1e-9)
    np.testing.assert_allclose(np.degrees(fig2.euler_zxy[0]), (90.0, -30.0, 0.0), atol=1e-6)
    assert np.all(fig2.qdot[0] == 0.0)
    assert len(fig2) == 5001 and fig2.t[-1] == pytest.approx(5.0)


def test_fig2_reaches_the_target_within_5_s(fig2):
    assert np.linalg.norm(fig2.e_p[-1]) < 1e-3
    assert math.degrees(fig2.theta_tilde[-1]) < 0.1
    np.testing.assert_allclose(np.degrees(fig2.euler_zxy[-1]), (90.0, 25.0, 0.0), atol=0.1)
    assert runner.settling_time(fig2) < 5.0
    assert not fig2.saturated.any()


def test_fig2_stays_clear_of_the_joint_limits(fig2, desc):
    margin = np.radians(10.0)
    assert np.all(fig2.q > desc.joint_range[:, 0] + margin)
    assert np.all(fig2.q < desc.joint_range[:, 1] - margin)


def test_fig2_energy_never_rises(fig2):
    """E(k+1) <= E(k) + 1e-9 E(0) every step: the discrete loop keeps Eq. (29)."""
    assert fig2.E[0] > 1.0
    assert np.max(np.diff(fig2.E)) <= 1e-9 * fig2.E[0]


def test_fig2_dissipation_integral_matches_the_energy_drop(fig2):
    """integral of D dt = E(0) - E(T), Eq. (25b), to 1e-3 of the drop.

    The gap is the semi-implicit Euler integrator's own energy error, first order in dt
    (measured 3.2e-4 of the drop at dt = 1 ms, 1.2e-4 at 0.5 ms, 9.2e-4 at 2 ms); a
    frame or sign error in the law shows up as a gap of order one.
    """
    drop = fig2.E[0] - fig2.E[-1]
    integral = np.sum(0.5 * (fig2.D[1:] + fig2.D[:-1])) * fig2.dt
    assert integral == pytest.approx(drop, rel=1e-3)


def test_euler_baseline_energy_uses_its_own_potential(desc):
    """On the Fig. 2 move (pitch far from 90 deg, no saturation) the Euler baseline's
    published E = K + 1/2 kp |e_p|^2 + 1/2 ko |e_phi|^2 never rises and its drop equals the
    integral of its published D (co |phidot|^2 in place of co |w|^2); with the quaternion
    potential in E the two differ by 5 %."""
    law = VsdLaw(ArmModel(desc), options=LawOptions(orientation_error="euler_zyx"))
    run = runner.run([TARGET], 1.5, law=law, start_pose=(START.x_d, START.xi_d))
    assert not run.saturated.any()
    assert np.max(np.diff(run.E)) <= 1e-9 * run.E[0]
    drop = run.E[0] - run.E[-1]
    integral = np.sum(0.5 * (run.D[1:] + run.D[:-1])) * run.dt
    assert drop > 1.0 and integral == pytest.approx(drop, rel=1e-3)


def test_runner_equals_a_hand_written_loop_bit_for_bit(desc):
    law = VsdLaw(ArmModel(desc))
    result = runner.run([TARGET], 0.2, law=law, q0=desc.home)
    sim = Physics(desc)
    sim.set_state(desc.home)
    for k in range(len(result) - 1):
        np.testing.assert_array_equal(sim.q, result.q[k])
        np.testing.assert_array_equal(sim.qdot, result.qdot[k])
        tau = law.compute(sim.q, sim.qdot, TARGET.x_d, TARGET.xi_d).tau
        np.testing.assert_array_equal(tau, result.tau[k])
        sim.step(tau)
        np.testing.assert_array_equal(sim.applied_effort, result.applied_effort[k])


def test_setpoints_switch_at_their_step(desc):
    second = runner.Setpoint(0.05, START.x_d, START.xi_d)
    result = runner.run([TARGET, second], 0.1, law=VsdLaw(ArmModel(desc)), q0=desc.home)
    assert np.all(result.segment[:50] == 0) and np.all(result.segment[50:] == 1)
    np.testing.assert_allclose(result.e_p[60], result.x[60] - START.x_d)
    with pytest.raises(ValueError):
        runner.run([second], 0.1, law=VsdLaw(ArmModel(desc)))


def test_euler_baseline_crossing_pitch_90_stays_finite_where_quaternions_converge(desc):
    """Set-point with ZYX pitch beyond 90 deg (Sec. 4.2): the Euler baseline misbehaves
    (the paper's point) but never yields NaN or an exception, and it saturates; the
    quaternion law settles on the same move."""
    x = np.array((0.3, -0.35, 0.2))
    start = (x, euler.zyx_to_quaternion(np.radians((-90.0, 60.0, 0.0))))
    goal = runner.Setpoint(0.0, x, euler.zyx_to_quaternion(np.radians((-90.0, 100.0, 0.0))))
    baseline = runner.run([goal], 2.0, law=VsdLaw(ArmModel(desc), options=LawOptions(orientation_error="euler_zyx")),
                          start_pose=start)
    for name in ("q", "qdot", "tau", "e_phi", "E", "jacobian_condition"):
        assert np.all(np.isfinite(getattr(baseline, name))), name
    assert baseline.saturated.mean() > 0.5
    assert math.degrees(baseline.theta_tilde[-1]) > 1.0
    quat = runner.run([goal], 2.0, law=VsdLaw(ArmModel(desc)), start_pose=start)
    assert np.linalg.norm(quat.e_p[-1]) < 1e-3 and math.degrees(quat.theta_tilde[-1]) < 0.1
    assert not quat.saturated.any()
