"""runner.run's fast path: a FastLaw is evaluated into its buffer and each step's buffer row is
logged whole, then split into the named columns. Held to the reference loop (VsdLaw, each
LawOutput field copied) on a whole Fig. 2-like run of the paper's arm and of the panda: the same
columns, shapes, dtypes and length, every value within 1e-12 (relative above 1, absolute below,
as test_fast_law.py), and bit for bit to the reference loop running the same FastLaw."""

import math

import numpy as np
import pytest

from vsd_core import arm, description, quaternion
from vsd_core.kinematics import ArmModel
from vsd_core.physics import Physics
from vsd_controller import runner
from vsd_controller.fast_law import FastLaw
from vsd_controller.law import LawOptions, VsdLaw

TOL = 1e-12
TURN = math.radians(-55.0)


def _paper():
    """The paper's Fig. 2 move, then back to the start pose at 1.5 s (a set-point switch)."""
    start = runner.Setpoint.from_zxy_deg(0.0, (0.25, -0.31, 0.1), (90.0, -30.0, 0.0))
    target = runner.Setpoint.from_zxy_deg(0.0, (0.35, -0.31, 0.3), (90.0, 25.0, 0.0))
    back = runner.Setpoint(1.5, start.x_d, start.xi_d)
    return arm.build_model(), [target, back], {"start_pose": (start.x_d, start.xi_d)}


def _panda():
    """The shipped-arm move of test_arms_closed_loop.py (Fig. 2's change from home), then back."""
    model = description.load_arm("panda").model
    kin = ArmModel(model=model)
    kin.update(kin.home)
    c, s = math.cos(TURN), math.sin(TURN)
    R_y = np.array(((c, 0.0, s), (0.0, 1.0, 0.0), (-s, 0.0, c)))
    target = runner.Setpoint(0.0, kin.x + (0.1, 0.0, 0.2), quaternion.from_matrix(R_y @ kin.R))
    back = runner.Setpoint(1.5, kin.x.copy(), quaternion.from_matrix(kin.R))
    return model, [target, back], {}


# (arm, gains, options): the paper's law as shipped; on the panda the torque rate limit too, so
# that saturated and rate_limited hold both values (the default gains saturate ~4 % of the steps,
# right after each set-point; stiffer ones move the two runs apart by ~1e-10: the closed loop
# amplifies the 1e-15 rounding differences, not the log).
CASES = {
    "paper": (_paper, None, None),
    "panda": (_panda, None, LawOptions(max_torque_rate=[2000.0])),
}


class _Spy(FastLaw):
    """A FastLaw that counts its evaluate calls and refuses compute (the reference loop's call)."""

    def __init__(self, *args):
        super().__init__(*args)
        self.evaluations = 0

    def evaluate(self, *args, **kwargs):
        self.evaluations += 1
        return super().evaluate(*args, **kwargs)

    def compute(self, *args, **kwargs):
        raise AssertionError("runner.run called compute on a FastLaw: the fast path was not taken")


class _ComputeOnly:
    """A FastLaw seen through compute only (no evaluate, no out): the reference loop runs it."""

    def __init__(self, *args):
        self.law = FastLaw(*args)
        self.arm_model, self.compute = self.law.arm_model, self.law.compute


def _run(case, law_class, duration=2.5):
    make, gains, options = CASES[case]
    model, setpoints, start = make()
    law = law_class(ArmModel(model=model), gains, options)
    result = runner.run(setpoints, duration, law=law, physics=Physics(model=model), **start)
    return result, getattr(law, "law", law)


@pytest.fixture(scope="module", params=tuple(CASES))
def runs(request):
    """(reference, fast, fast law) of one case."""
    ref, _ = _run(request.param, VsdLaw)
    fast, law = _run(request.param, _Spy)
    return ref, fast, law


def _assert_same_arrays(ref, fast, tol):
    assert ref.arrays.keys() == fast.arrays.keys()
    for name, a in ref.arrays.items():
        b = fast.arrays[name]
        assert (a.dtype, a.shape) == (b.dtype, b.shape), name
        if a.dtype == bool or a.dtype.kind == "i":
            assert np.array_equal(a, b), name
            continue
        assert np.array_equal(np.isnan(a), np.isnan(b)), name   # jacobian_condition: NaN off Euler
        ok = ~np.isnan(a)
        err = np.abs(a[ok] - b[ok]) / np.maximum(1.0, np.abs(a[ok]))
        assert np.all(err <= tol), f"{name}: relative error {err.max():.2e}"


def test_the_fast_path_is_taken_once_per_step(runs):
    ref, fast, law = runs
    assert law.compiled
    assert len(fast) == len(ref) == 2501
    assert law.evaluations == len(fast)


def test_every_array_equals_the_reference_loop(runs):
    ref, fast, _ = runs
    _assert_same_arrays(ref, fast, TOL)


def test_the_run_exercises_every_kind_of_column(runs):
    """Both segments, and on the panda the bools and rate_limited both ways (else the
    comparison above could not see a wrong column of them)."""
    ref, fast, law = runs
    assert set(ref.segment) == {0, 1}
    assert fast.saturated.dtype == bool and ref.rate_limited.dtype == float
    if law.options.max_torque_rate:
        assert ref.saturated.any() and not ref.saturated.all()
        assert ref.rate_limited.any() and not ref.rate_limited.all()
    assert np.linalg.norm(fast.e_p[-1]) < np.linalg.norm(fast.e_p[0])
    if not law.options.max_torque_rate:          # the paper's law: E never rises (Eq. 25b)
        E = fast.E[fast.segment == 1]
        assert E[0] > 0.1 and np.max(np.diff(E)) <= 1e-9 * E[0]


@pytest.mark.parametrize("case", tuple(CASES))
def test_the_same_fast_law_through_compute_gives_the_same_bits(case):
    """The reference loop over the same FastLaw's compute: identical arrays (the split only
    moves numbers, it computes none)."""
    loop, _ = _run(case, _ComputeOnly, duration=1.7)
    fast, _ = _run(case, _Spy, duration=1.7)
    _assert_same_arrays(loop, fast, 0.0)
