"""The sim's compiled per-step path (vsd_sim/_step.c, vsd_sim.fast; issue 21) against the
readable one it stands in for: commands.check_command's verdict and clamping, Physics.step's
trajectory bit for bit, the state's bytes, on every shipped arm and the paper's arm. The sim
node with and without it: tests/test_faults_commands.py (the not-built case)."""
import importlib

import numpy as np
import pytest

from vsd_core import description
from vsd_core.arm import JointOrder
from vsd_core.physics import Physics
from vsd_ros import robot, wire
from vsd_sim import fast
from vsd_sim.commands import CommandError, check_command

RNG = np.random.default_rng(2121)
ARMS = ['paper', *description.shipped_arms()]


def _arm(name):
    return robot.load({} if name == 'paper' else {'arm': name})


def test_the_extension_is_built_in_the_installed_tree():
    importlib.import_module('vsd_sim._step')
    assert fast.MISSING is None


@pytest.mark.parametrize('arm', ARMS)
def test_check_gives_the_reference_verdict_and_torque(arm):
    a = _arm(arm)
    limits = np.asarray(a.effort_limit, dtype=float)
    order = JointOrder(list(a.joint_names))
    from vsd_sim import _step
    for k in range(300):
        tau = RNG.normal(size=len(limits)) * limits * RNG.choice([0.3, 1.0, 3.0])
        if k % 7 == 0:
            tau[RNG.integers(len(tau))] = RNG.choice([np.nan, np.inf, -np.inf])
        if k % 11 == 0:
            tau[0] = limits[0]                       # on the limit: not clamped
        got = tau.copy()
        verdict = _step.check(got, limits)
        try:
            ref, clamped = check_command([], tau.tolist(), order, limits)
        except CommandError:
            assert verdict == -1 and np.array_equal(got, tau, equal_nan=True)   # unchanged
            continue
        assert verdict == int(clamped)
        assert np.array_equal(got.view(np.uint64), ref.view(np.uint64))


@pytest.mark.parametrize('arm', ARMS)
def test_step_follows_physics_step_bit_for_bit_and_the_state_bytes_match(arm):
    a = _arm(arm)
    names, limits = list(a.joint_names), np.asarray(a.effort_limit, dtype=float)
    ref, twin = Physics(model=a.model), Physics(model=a.model)
    for p in (ref, twin):
        p.reset_home()
    f = fast.FastStep(twin, names, limits)
    encoder = wire.JointStateEncoder(names)
    for _ in range(200):
        tau = RNG.normal(size=len(names)) * limits * 0.2
        ref.step(tau)
        f.step(tau)
        for field in ('qpos', 'qvel', 'qacc', 'actuator_force', 'time'):
            assert np.array_equal(np.asarray(getattr(ref.data, field)), np.asarray(getattr(twin.data, field)))
        assert f.time_ns() == round(ref.data.time * 1e9)
    for t in (0.0005, 0.0015, 0.0025, 1.0000000005, 2.5e-9, 3.5e-9, 1234.5678901235):   # ties, even and odd
        twin.data.time = t
        assert f.time_ns() == round(t * 1e9)
    ns = round(ref.data.time * 1e9)
    d = ref.data
    assert f.state(ns) == encoder.encode(ns, d.qpos.tolist(), d.qvel.tolist(), d.actuator_force.tolist())


def _same_answer(got, want):
    if isinstance(want, tuple):     # for_step: (tau or None, age or None)
        (gt, ga), (wt, wa) = got, want
        return ga == wa and (gt is None) == (wt is None) and (wt is None or np.array_equal(gt, wt))
    return got == want


@pytest.mark.parametrize('seed', range(6))
def test_command_age_gives_the_references_answers_and_counts(seed):
    """Random sequences of what the sim does (offers of fresh, old, future and repeated stamps,
    steps, clears with a floor, max_age changes) to the reference and the compiled CommandAge:
    every answer, the held stamp, the ages and every counter the same."""
    from vsd_sim.command_age import CommandAge
    rng = np.random.default_rng(seed)
    ms = 1_000_000
    ref, got = CommandAge(ms, 5 * ms), fast.CommandAge(ms, 5 * ms, 7)
    now = 0
    counters = ('expired_commands', 'out_of_order', 'skipped_states', 'late_commands', 'expired_steps')
    for _ in range(3000):
        op = rng.choice(['offer', 'offer', 'step', 'step', 'step', 'clear', 'max_age', 'age'],
                        p=[0.3, 0.1, 0.2, 0.15, 0.15, 0.03, 0.02, 0.05])
        if op == 'offer':
            stamp = now - int(rng.integers(-1, 9)) * ms       # future, fresh, old, too old
            tau = rng.normal(size=7)
            assert got.offer(stamp, tau, now) == ref.offer(stamp, tau.copy(), now)
        elif op == 'step':
            assert _same_answer(got.for_step(now), ref.for_step(now))
            now += ms * int(rng.integers(0, 3))
        elif op == 'clear':
            floor = now if rng.random() < 0.5 else -1
            got.clear(floor_ns=floor) if rng.random() < 0.5 else got.clear(floor)
            ref.clear(floor_ns=floor)
        elif op == 'max_age':
            got.max_age_ns = ref.max_age_ns = int(rng.integers(0, 8)) * ms
        else:
            assert got.age_ns(now) == ref.age_ns(now)
        assert got.held_stamp_ns == ref.held_stamp_ns
        assert [getattr(got, c) for c in counters] == [getattr(ref, c) for c in counters]
        if rng.random() < 0.01:
            assert got.ages.take() == ref.ages.take()
    assert got.ages.take() == ref.ages.take()
    assert got.ages.take() == ref.ages.take()       # both empty now
    assert sum(getattr(ref, c) for c in counters) > 100, 'the sequence exercised the rules'


def test_command_age_holds_a_copy_and_hands_out_the_applied_one():
    c = fast.CommandAge(1_000_000, 5_000_000, 3)
    tau = np.array([1.0, 2.0, 3.0])
    c.offer(0, tau, 0)
    tau[:] = 9.0                                # the caller's buffer reused (FastStep's)
    applied, age = c.for_step(0)
    assert age == 0 and applied.tolist() == [1.0, 2.0, 3.0]
    with pytest.raises(ValueError, match='float64'):
        c.offer(1_000_000, np.zeros(2), 1_000_000)
    assert c.held_stamp_ns == 0


def test_command_reads_the_sims_own_layout_and_leaves_the_rest_to_the_reference():
    a = _arm('paper')
    names, limits = list(a.joint_names), np.asarray(a.effort_limit, dtype=float)
    f = fast.FastStep(Physics(model=a.model), names, limits)
    own = wire.EffortCommandEncoder(names)
    tau = limits * np.linspace(-2, 2, len(names))       # beyond the limits at both ends
    ns, got, clamped = f.command(own.encode(3, 4_000_000, tau.tolist()))
    ref, ref_clamped = check_command(names, tau.tolist(), JointOrder(names), limits)
    assert ns == 3_004_000_000 and clamped == ref_clamped is True
    assert np.array_equal(got, ref)
    again = f.command(own.encode(3, 5_000_000, (tau * 0).tolist()))
    assert again[0] == 3_005_000_000 and again[2] is False and not again[1].any()
    bad = tau.copy()
    bad[3] = np.nan
    assert f.command(own.encode(1, 0, bad.tolist())) is None                       # not finite
    assert f.command(wire.EffortCommandEncoder(names[::-1]).encode(1, 0, tau.tolist())) is None
