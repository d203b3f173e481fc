"""Fault suite, commands: a bad `effort_command` never reaches the physics (rejected, or clamped
to the effort limits) and the sim keeps stepping with the last good command; no command older
than `max_command_age` is applied (the brake, or zero torque, instead); a controller that
dies mid-run meets the timeout policy, and lockstep resumes when a new controller process
starts. Rows of docs/FAULTS.md."""
import os
import re
import signal
import time

import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from vsd_msgs.msg import EffortCommand

from vsd_core.arm import JOINT_NAMES, load_description

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PRODUCTION = os.path.join(REPO, 'config', 'vsd.yaml')
DATA_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
NAMES = list(JOINT_NAMES)
LIMITS = np.array(load_description().effort_limit, dtype=float)
TAU_A = np.array([0.5, -0.5, 0.2, 0.1, 0.0, 0.05, -0.02])
TAU_B = np.array([-0.3, 0.4, 0.0, -0.1, 0.02, 0.0, 0.01])
NAN, INF = float('nan'), float('inf')


def stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


@pytest.fixture
def sim_rig(context, executor, spin, collector, request):
    """A sim node (overrides from the `sim_params` marker) and a scripted stand-in controller."""
    from vsd_sim.sim_node import SimNode
    marker = request.node.get_closest_marker('sim_params')
    overrides = [Parameter(k, value=v) for k, v in (marker.args[0] if marker else {}).items()]
    sim = SimNode(context=context, parameter_overrides=overrides)
    executor.add_node(sim)
    col = collector({'joint_states': JointState})
    pub = col.node.create_publisher(EffortCommand, 'effort_command', DATA_QOS)
    states = col.msgs['joint_states']
    assert spin(executor, lambda: pub.get_subscription_count() > 0 and states, 10.0)

    class Rig:
        node = sim

        def command(self, effort, names=NAMES, stamp_of=None):
            m = EffortCommand(name=list(names), effort=[float(v) for v in effort])
            m.header.stamp = (stamp_of or states[-1]).header.stamp
            pub.publish(m)

        def step(self, effort, names=NAMES):
            """Answer the newest state with `effort`; return the state the sim publishes next."""
            last = stamp_ns(states[-1])
            self.command(effort, names)
            assert spin(executor, lambda: stamp_ns(states[-1]) > last, 10.0), 'the sim did not step'
            return states[-1]

        states = col.msgs['joint_states']

        def passed(self):
            """The torque the sim passed to the physics for its last step (MuJoCo's ctrl: what
            the sim applies, before MuJoCo's own actuator limit clamps it again)."""
            return sim.physics.data.ctrl.copy()

    yield Rig()
    sim.destroy_node()


def effort(state):
    return np.array(state.effort)


def assert_finite(states):
    for s in states:
        assert np.all(np.isfinite(s.position)) and np.all(np.isfinite(s.velocity))
        assert np.all(np.isfinite(s.effort)) and np.all(np.abs(s.effort) <= LIMITS + 1e-9)


BAD_COMMANDS = {
    'nan': ([0.1, NAN, 0.0, 0.0, 0.0, 0.0, 0.0], NAMES, 'non-finite effort'),
    '+inf': ([0.0] * 6 + [INF], NAMES, 'non-finite effort'),
    '-inf': ([-INF] + [0.0] * 6, NAMES, 'non-finite effort'),
    'short': ([0.1] * 6, NAMES[:6], 'expected 7 efforts, got 6'),
    'long': ([0.1] * 8, NAMES + ['joint8'], 'expected 7 efforts, got 8'),
    'empty': ([], [], 'expected 7 efforts, got 0'),
    'unknown-names': ([0.1] * 7, [f'j{i}' for i in range(7)], 'do not match'),
    'duplicate-name': ([0.1] * 7, NAMES[:6] + ['joint1'], 'do not match'),
    'names-short': ([0.1] * 7, NAMES[:6], 'do not match'),
}


@pytest.mark.parametrize('case', list(BAD_COMMANDS))
def test_bad_command_is_rejected_and_the_last_good_one_kept(sim_rig, case, capfd):
    values, names, reason = BAD_COMMANDS[case]
    s1 = sim_rig.step(TAU_A)
    s2 = sim_rig.step(values, names)                 # it still steps, with the last good one
    s3 = sim_rig.step(TAU_B)
    assert [stamp_ns(s) for s in (s1, s2, s3)] == [1_000_000, 2_000_000, 3_000_000]
    assert np.allclose(effort(s1), TAU_A) and np.array_equal(effort(s2), effort(s1))
    assert np.allclose(effort(s3), TAU_B)
    assert sim_rig.node.stats['rejected_commands'] == 1 and sim_rig.node.stats['steps'] == 3
    assert_finite(sim_rig.states)
    err = capfd.readouterr().err
    assert 'effort_command rejected' in err and reason in err and 'keeping the last good command' in err


@pytest.mark.parametrize('scale', [1e6, -1e6, 1.5], ids=['1e6', '-1e6', '1.5x-limits'])
def test_oversized_command_is_clamped_to_the_limits(sim_rig, scale, capfd):
    sim_rig.step(TAU_A)
    s = sim_rig.step(scale * (LIMITS if abs(scale) < 10 else np.ones(7)))
    assert np.array_equal(effort(s), np.sign(scale) * LIMITS)
    assert np.array_equal(sim_rig.passed(), np.sign(scale) * LIMITS)   # clamped by the sim itself
    assert sim_rig.node.stats['clamped_commands'] == 1 and sim_rig.node.stats['rejected_commands'] == 0
    assert_finite(sim_rig.states)
    assert 'effort_command clamped to the effort limits' in capfd.readouterr().err


def test_partly_oversized_command_clamps_only_those_joints(sim_rig):
    sim_rig.step(TAU_A)
    tau = TAU_B.copy()
    tau[3] = 1e4
    s = sim_rig.step(tau)
    expected = TAU_B.copy()
    expected[3] = LIMITS[3]
    assert np.allclose(effort(s), expected)
    assert np.array_equal(sim_rig.passed(), expected)   # the sim's clamp, not only MuJoCo's
    assert sim_rig.node.stats['clamped_commands'] == 1


def test_command_with_joints_in_another_order_is_reordered(sim_rig):
    order = [3, 0, 6, 1, 5, 2, 4]
    s = sim_rig.step(TAU_A[order], [NAMES[i] for i in order])
    assert np.allclose(effort(s), TAU_A) and sim_rig.node.stats['rejected_commands'] == 0


def test_command_without_names_is_taken_in_joint_order(sim_rig):
    s = sim_rig.step(TAU_A, names=[])
    assert np.allclose(effort(s), TAU_A)


def test_answer_to_an_older_state_is_ignored(sim_rig, executor, spin, capfd):
    s1 = sim_rig.step(TAU_A)
    first = sim_rig.states[0]
    sim_rig.command(TAU_B, stamp_of=first)          # answers t = 0, the sim waits for t = 1 ms
    assert spin(executor, lambda: sim_rig.node.stats['stale_commands'] == 1, 10.0)
    assert stamp_ns(sim_rig.states[-1]) == stamp_ns(s1) and sim_rig.node.stats['steps'] == 1
    s2 = sim_rig.step(TAU_B)
    assert np.allclose(effort(s2), TAU_B)
    assert 'ignored: waiting for t = 0.001 s' in capfd.readouterr().err


def test_bad_first_command_does_not_start_time(sim_rig, executor, spin):
    """Before any good command the sim stands still (re-publishing t = 0) instead of stepping."""
    sim_rig.command([NAN] * 7)
    assert spin(executor, lambda: sim_rig.node.stats['rejected_commands'] == 1, 10.0)
    n = len(sim_rig.states)
    assert spin(executor, lambda: len(sim_rig.states) > n, 5.0)   # re-published, not stepped
    assert sim_rig.node.stats['steps'] == 0 and all(stamp_ns(s) == 0 for s in sim_rig.states)
    s = sim_rig.step(TAU_A)
    assert stamp_ns(s) == 1_000_000 and np.allclose(effort(s), TAU_A)


@pytest.mark.sim_params({'command_timeout': 0.05, 'timeout_policy': 'zero'})
def test_silent_controller_meets_the_zero_policy_and_lockstep_resumes(sim_rig, executor, spin, capfd):
    for _ in range(5):
        sim_rig.step(TAU_A)
    assert spin(executor, lambda: stamp_ns(sim_rig.states[-1]) >= 8_000_000, 10.0)
    assert sim_rig.node.stats['command_timeouts'] >= 3
    timed_out = [s for s in sim_rig.states if stamp_ns(s) > 5_000_000]
    assert len(timed_out) >= 3 and all(np.array_equal(effort(s), np.zeros(7)) for s in timed_out)
    ns = [stamp_ns(s) for s in sim_rig.states[-4:]]
    assert np.all(np.diff(ns) == 1_000_000)                  # one step per timeout, no jumps
    s = sim_rig.step(TAU_B)
    assert np.allclose(effort(s), TAU_B)
    assert_finite(sim_rig.states)
    err = capfd.readouterr().err
    assert 'within 0.05 s: stepping with the zero policy' in err
    assert 'timeout step(s): lockstep again' in err


@pytest.mark.sim_params({'mode': 'realtime', 'max_command_age': 10.0})
def test_realtime_bad_command_keeps_the_held_one(sim_rig, executor, spin):
    """Real time: zero-order hold of the last good command through a NaN and a short one
    (max_command_age 10 s: this one command is held for the whole test)."""
    sim_rig.command(TAU_A)
    assert spin(executor, lambda: np.allclose(effort(sim_rig.states[-1]), TAU_A), 10.0)
    sim_rig.command([NAN] * 7)          # one at a time: real time takes the newest command only
    assert spin(executor, lambda: sim_rig.node.stats['rejected_commands'] == 1, 10.0)
    sim_rig.command([1.0] * 3, NAMES[:3])
    assert spin(executor, lambda: sim_rig.node.stats['rejected_commands'] == 2, 10.0)
    n = len(sim_rig.states)
    assert spin(executor, lambda: len(sim_rig.states) > n + 50, 10.0)
    assert all(np.allclose(effort(s), TAU_A) for s in sim_rig.states[n:])
    assert_finite(sim_rig.states)


def brake(before, after, damping=2.0):
    """The brake torque the sim applies over the step from state `after` (1 ms after state
    `before`): MuJoCo's bias torques of the last step's state (`before`) minus damping x
    the velocity of `after`, clamped to the effort limits."""
    from vsd_core.physics import Physics
    p = Physics()
    p.set_state(np.array(before.position), np.array(before.velocity))
    return np.clip(p.data.qfrc_bias - damping * np.array(after.velocity), -LIMITS, LIMITS)


def kinetic_energy(state):
    """1/2 qdot^T H(q) qdot of a joint state, J (MuJoCo's mass matrix, armature included)."""
    import mujoco
    from vsd_core.physics import Physics
    p = Physics()
    p.set_state(np.array(state.position), np.array(state.velocity))
    H = np.zeros((p.nv, p.nv))
    mujoco.mj_fullM(p.model, p.data, H)
    return 0.5 * p.qdot @ H @ p.qdot


@pytest.mark.sim_params({'mode': 'realtime'})
@pytest.mark.parametrize('policy', ['hold', 'brake', 'zero'])
def test_realtime_command_older_than_max_command_age_is_not_applied(sim_rig, executor, spin, capfd, policy):
    """Real time, max_command_age 5 ms: one command, then silence. It is applied while it is
    at most 5 ms old (at most 6 steps: from its own state on), never after; from then on every
    step goes with the fallback: hold and brake brake (gravity and bias compensation, joint
    damping: the kinetic energy only falls), zero applies zero torque. Counted and logged."""
    sim_rig.node.set_parameters([Parameter('timeout_policy', value=policy)])
    held = sim_rig.node.command_age

    def applied():
        return held.held_stamp_ns is not None and any(
            stamp_ns(s) > held.held_stamp_ns and np.allclose(effort(s), TAU_A) for s in sim_rig.states[-20:])

    # The newest state the test has seen may already be > 5 ms old, and on a slow machine a
    # command can be held on arrival yet expire before the next step: send again until one
    # has been applied to at least one step, so there is motion for the brake to take out.
    for _ in range(50):
        sim_rig.command(TAU_A)
        if spin(executor, applied, 0.2):
            break
    stamp = held.held_stamp_ns
    assert applied(), 'no command was fresh enough to be applied'
    expired_before = held.expired_steps          # steps of earlier attempts that expired unapplied
    assert spin(executor, lambda: held.expired_steps > expired_before + 100, 10.0)
    states = [s for s in sim_rig.states if stamp_ns(s) > stamp]
    with_a = [s for s in states if np.allclose(effort(s), TAU_A)]
    assert all(stamp_ns(s) <= stamp + 6_000_000 for s in with_a)    # age 0 ... 5 ms
    late = [s for s in states if stamp_ns(s) > stamp + 6_000_000]
    assert len(late) > 50
    for before, after, s in zip(late, late[1:], late[2:]):
        assert stamp_ns(s) - stamp_ns(after) == stamp_ns(after) - stamp_ns(before) == 1_000_000
        expected = np.zeros(7) if policy == 'zero' else brake(before, after)
        np.testing.assert_allclose(effort(s), expected, rtol=0.0, atol=1e-9)
    if policy != 'zero':                # the brake only ever takes kinetic energy out
        energy = [kinetic_energy(s) for s in late]
        assert np.max(np.diff(energy)) <= 1e-12 and energy[-1] < energy[0]
    assert_finite(sim_rig.states)
    fallback = 'zero torque' if policy == 'zero' else 'the brake'
    assert f'(> max_command_age 5 ms): stepping with {fallback}' in capfd.readouterr().err


@pytest.mark.sim_params({'mode': 'realtime'})
def test_realtime_command_too_old_on_arrival_is_not_applied(sim_rig, executor, spin, capfd):
    """A command answering a state 10 ms before the sim's time is dropped on arrival
    (expired_commands), not even briefly applied."""
    assert spin(executor, lambda: len(sim_rig.states) > 30, 10.0)
    old = sim_rig.states[-30]
    n = len(sim_rig.states)
    sim_rig.command(TAU_A, stamp_of=old)
    assert spin(executor, lambda: sim_rig.node.command_age.expired_commands == 1, 10.0)
    assert spin(executor, lambda: len(sim_rig.states) > n + 20, 10.0)
    assert not any(np.allclose(effort(s), TAU_A) for s in sim_rig.states)
    assert sim_rig.node.command_age.held_stamp_ns is None
    assert 'ms old (> max_command_age 5 ms): not applied' in capfd.readouterr().err


def test_killed_controller_meets_the_timeout_policy_and_a_new_one_resumes_lockstep(
        processes, collector, executor, spin):
    """Multi-process: a controller stalled past command_timeout (SIGSTOP, then SIGCONT) is
    held and lockstep resumes; then SIGKILL it: the sim steps once per command_timeout with
    the held command while it is at most max_command_age (5 ms: 5 steps) old, then with the
    brake; it stays finite and logs both; a new controller process restores lockstep."""
    ros = ['--ros-args', '--params-file', PRODUCTION]
    # A deep reader queue: the test does not spin while it kills the controller, and a busy
    # machine's lockstep runs well over the collector's usual 1000 states meanwhile (the
    # oldest, the last commanded one among them, would be overwritten).
    col = collector({'joint_states': JointState},
                    qos=QoSProfile(depth=20_000, reliability=ReliabilityPolicy.RELIABLE))
    states = col.msgs['joint_states']
    # warn_period 0: every timeout is logged (throttled, the one after the kill could be
    # swallowed by one a slow machine's controller caused less than a second before it).
    sim = processes('vsd_sim', 'sim_node', *ros, '-p', 'command_timeout:=0.2', '-p', 'warn_period:=0.0')
    # The controller only once the collector gets the sim's states: lockstep starts with the
    # collector matched, so it sees every state from the first step on (none published before).
    assert spin(executor, lambda: states, 30.0), sim.output
    controller = processes('vsd_controller', 'controller_node', *ros)
    spin_a_bit = lambda: executor.spin_once(timeout_sec=0.02)  # noqa: E731
    assert spin(executor, lambda: len(states) > 300, 30.0), sim.output + controller.output
    # A live controller stalled past command_timeout, as a slow machine's may be (SIGSTOP):
    # the sim holds, then lockstep again once it answers. The kill below must be told apart
    # from it: the first timeout in the whole log is this one, not the one after the kill.
    controller.popen.send_signal(signal.SIGSTOP)
    try:
        assert sim.wait_for('stepping with the hold policy', 10.0, spin_a_bit), sim.output
    finally:
        controller.popen.send_signal(signal.SIGCONT)
    assert sim.wait_for('lockstep again', 10.0, spin_a_bit), sim.output
    n_resumed = len(states)
    assert spin(executor, lambda: len(states) > n_resumed + 300, 30.0), sim.output + controller.output
    since = len(sim.output)                   # what the sim logs from here on is about the kill
    assert controller.kill(signal.SIGKILL) == -signal.SIGKILL
    t_kill = time.monotonic()
    assert sim.wait_for('stepping with the hold policy', 10.0, spin_a_bit, since=since), sim.output
    t_last = re.search(r'no effort_command for t = (\d+\.\d{3}) s within', sim.output[since:])
    assert t_last, sim.output
    ns_last = round(float(t_last[1]) * 1000) * 1_000_000
    # 5 timeout steps with the held command, then the brake: wait for 3 braked states.
    assert sim.wait_for('stepping with the brake', 10.0, spin_a_bit, since=since), sim.output
    assert spin(executor, lambda: stamp_ns(states[-1]) >= ns_last + 8_000_000, 10.0)
    timed_out = [s for s in states if stamp_ns(s) > ns_last]
    # The held command is the last command the controller sent: the state it stepped to (the
    # one the first timeout waited an answer for) shows it. Gravity compensation makes it
    # non-zero, so the zero policy would fail here. Timeout step k applies it k ms old.
    [last_commanded] = [s for s in states if stamp_ns(s) == ns_last]
    assert np.linalg.norm(effort(last_commanded)) > 1.0, effort(last_commanded)
    held = [s for s in timed_out if stamp_ns(s) <= ns_last + 5_000_000]
    braked = [s for s in timed_out if stamp_ns(s) > ns_last + 5_000_000]
    assert len(held) == 5 and len(braked) >= 3
    assert all(np.array_equal(effort(s), effort(last_commanded)) for s in held)
    for before, after, s in zip([held[-2], held[-1]] + braked, [held[-1]] + braked, braked):
        np.testing.assert_allclose(effort(s), brake(before, after), rtol=0.0, atol=1e-9)
    assert np.all(np.diff([stamp_ns(s) for s in timed_out]) == 1_000_000)
    # About one step per command_timeout: the sim did not run on without a controller.
    assert len(timed_out) <= (time.monotonic() - t_kill) / 0.2 + 2
    since = len(sim.output)
    processes('vsd_controller', 'controller_node', *ros)
    assert sim.wait_for('lockstep again', 20.0, spin_a_bit, since=since), sim.output
    n_back = len(states)
    assert spin(executor, lambda: len(states) > n_back + 300, 30.0), sim.output
    assert_finite(states)
    assert sim.popen.poll() is None and 'Traceback' not in sim.output


def test_without_the_compiled_sim_step_the_sim_warns_once_and_steps_the_same(context, monkeypatch, capfd):
    """Lockstep, the same commands (clamped ones, one not finite, some with the names in another
    order): the same joint_states bytes and counts with the compiled path (vsd_sim.fast) and
    without it, as in a tree whose C extensions did not build; that one says so once."""
    from vsd_ros import wire
    from vsd_sim import fast
    from vsd_sim.sim_node import SimNode

    def run(use_fast):
        if not use_fast:
            monkeypatch.setattr(fast, 'MISSING', 'off for the test')   # what the node warns
        sim = SimNode(context=context)
        try:
            if not use_fast:
                assert sim._fast is None
                err = capfd.readouterr().err
                assert err.count('off for the test') == 1, err
            published = []
            sim._state_pub.publish = published.append      # the bytes, not DDS
            own = wire.EffortCommandEncoder(sim.joint_names)
            reversed_ = wire.EffortCommandEncoder(sim.joint_names[::-1])
            for k in range(100):
                sec, nanosec = divmod(sim.awaiting_ns, 1_000_000_000)
                tau = np.sin(np.arange(7.0) + 0.1 * k) * 1.5 * sim._limits   # some clamped
                if k == 50:     # not finite: rejected (the reference path says why), no step
                    sim._on_raw_command(own.encode(sec, nanosec, [float('nan')] * 7))
                if k % 10 == 3:     # the names in another order: the reference path reorders
                    sim._on_raw_command(reversed_.encode(sec, nanosec, tau[::-1].tolist()))
                else:
                    sim._on_raw_command(own.encode(sec, nanosec, tau.tolist()))
            return published, dict(sim.stats)
        finally:
            sim.destroy_node()
            monkeypatch.undo()
    fast_states, fast_stats = run(True)
    ref_states, ref_stats = run(False)
    assert len(fast_states) == 100 and fast_states == ref_states
    assert fast_stats == ref_stats and fast_stats['clamped_commands'] > 0
    assert fast_stats['rejected_commands'] == 1 and fast_stats['steps'] == 100
