"""`make bench`: every vsd benchmark in one run, each figure next to the bare loop's.

Prints a table and writes bench/latest.json. Sections, in this order:
  bare       the ROS-free closed loop (model terms + Eq. (22) + mj_step), steps/s
  inproc     lockstep, sim + controller + goal in one process, per executor (events, single):
             steps/s and the round trip state published -> command back in the sim, us
  floor      the rclpy floor of the node set's own message pattern (bench/bench_floor.py: the
             same messages per step, callbacks that do no work, one process, EventsExecutor),
             rounds alternating with the node set in one process: lockstep_vs_floor
  multiproc  lockstep, sim and controller as two processes on loopback (and + goal: three)
  realtime   the sim's 1 kHz timing loop alone (no ROS: the machine's limit), then real time with
             sim + controller + goal + recorder as processes: period jitter, missed cycles,
             real-time factor and command age from the sim's ~/status, the controller's compute
             time, messages missing from the bag; the same again with a busy loop on every core
             (overload); paced lockstep at real_time_factor 1 in one process (the factor reached).
             Each process's CPU time per 1 kHz callback
             (bench/stepcost.py): step_cost_us {sim, controller, goal, recorder}
  wake       what one publish costs its thread by what the reader is doing: none, another process
             busy taking, or asleep between 1 kHz publishes (bench/bench_wake.py: the wake-up
             every real-time publish pays, beyond the nodes' code)
  slow       issue 21's machine 3x slower, emulated (two busy loops per core): lockstep as
             three processes, real time with the recorder
  idle       all_in_one (production YAML, no goal) as a process: paced at real time by default,
             the cores' worth of CPU it uses and the factor it reaches; with real_time_factor 0
             the factor it reaches (figures the tests asserted until issue 22)
  bag        recorder and raw MCAP writer throughput, analysis read speed (bench/bench_bag.py)
  study      gain-study trials/s serially and on a local Ray with 2 workers, Ray's start-up time,
             the cost model of a 10^5-trial study (bench/bench_study.py)
  demo       `make demo` wall time, one run at a time and --jobs = the cores (--quick: 2 short runs)
--quick shortens every figure (a CI smoke, < 2 min). Numbers from one run on a loaded machine
are noisy: compare figures within one latest.json, not across machines or runs. --baseline TREE
runs each section in TREE (an older commit's worktree, set up) right after this tree's: its
figures beside, in the same run.

Run: scripts/with-env.sh python bench/bench.py [--quick] [--only SECTION ...] [--out FILE]
                                               [--baseline TREE]
"""
import argparse
import contextlib
import json
import os
import platform
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# A private DDS domain, loopback only: the bench never sees a test run (domains 1-100) or a
# user's nodes. 215-232 keep Fast DDS's ports above Linux's ephemeral range.
os.environ['ROS_DOMAIN_ID'] = os.environ.get('VSD_BENCH_DOMAIN_ID', str(215 + os.getpid() % 18))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
# The tree under test: this one, or (VSD_BENCH_TREE, set by --baseline for its runs) another
# worktree: its install and config, measured by this tree's bench code and meters
ROOT = Path(os.environ.get('VSD_BENCH_TREE', REPO))
VSD = str(ROOT / 'config' / 'vsd.yaml')
FIG2 = str(ROOT / 'config' / 'fig2.yaml')
START_POSE = ['-p', 'initial_state:=pose', '-p', 'initial_position:=[0.25, -0.31, 0.1]',
              '-p', 'initial_orientation_zxy_deg:=[90.0, -30.0, 0.0]']
sys.path.insert(0, str(HERE))          # bench_core, bench_bag, bench_floor
sys.path.insert(0, str(REPO / 'tests'))   # harness: the processes and waits the tests use
import harness  # noqa: E402
from harness import Process, busy_loops, spin_until  # noqa: E402
import stepcost  # noqa: E402

harness.INSTALL = str(ROOT / 'ros2_ws' / 'install')

SECTIONS = ('bare', 'inproc', 'floor', 'multiproc', 'realtime', 'wake', 'idle', 'slow', 'bag', 'study', 'demo')
# demo_plan: None = the whole of config/demo.yaml as `make demo` runs it; else (the first n runs
# of it, each for duration s)
FULL = dict(bare_steps=20_000, inproc_s=5.0, floor_rounds=3, floor_s=3.0, multiproc_s=8.0,
            realtime_s=60.0, overload_s=30.0, paced_s=10.0, recorder_msgs=50_000, raw_msgs=100_000,
            analysis_msgs=1_000_000, study_trials=40, demo_plan=None, idle_s=10.0, wake_n=3000)
QUICK = dict(bare_steps=3_000, inproc_s=1.5, floor_rounds=2, floor_s=1.0, multiproc_s=3.0,
             realtime_s=6.0, overload_s=4.0, paced_s=2.0, recorder_msgs=5_000, raw_msgs=20_000,
             analysis_msgs=100_000, study_trials=8, idle_s=3.0, wake_n=500,
             demo_plan=(2, 1.0))
TARGETS = {   # issue 7; a figure without a target is informative
    'lockstep_inproc_rtf': ('>=', 15.0),   # issue 21 (issue 7: 10)
    'lockstep_multiproc_rtf': ('>=', 2.0),
    'ros_overhead_ratio': ('<=', 2.0),
    'realtime_rtf': ('~', 1.0),
    'realtime_period_jitter_us.p99': ('<=', 200.0),
    'realtime_missed_cycles': ('<=', 0),
    'recorder_lost_messages': ('<=', 0),
    'analyze_msgs_per_s': ('>=', 1e6),
    # issue 11: 1 kHz, so 2 periods = 2000 us; under overload never above max_command_age (5 ms)
    'realtime_command_age_us.p99': ('<=', 2000.0),
    'realtime_command_age_us.max': ('<=', 5000.0),
    'realtime_overload_command_age_us.max': ('<=', 5000.0),
    'realtime_overload_recorder_lost_messages': ('<=', 0),
    'paced_rtf': ('~', 1.0),
    'lockstep_vs_floor': ('>=', 0.8),    # issue 17 (issue 21 asks >= 0.6)
    # issue 21: thread CPU time per step inside each process (bench/stepcost.py), real-time run
    'step_cost_us.controller.p50': ('<=', 20.0),
    'sim_beyond_mj_step_us.p50': ('<=', 15.0),
    'realtime_late_commands_pct': ('<=', 1.0),
    'realtime_skipped_states_pct': ('<=', 1.0),
    'realtime_overload_late_commands_pct': ('<=', 5.0),
    # issue 21 deliverable 4: the machine emulated 3x slower
    'slow_lockstep_3proc_rtf': ('>=', 1.0),
    'slow_realtime_command_age_us.p99': ('<=', 3000.0),
    'slow_realtime_late_commands_pct': ('<=', 5.0),
    # issue 22: the figures tests/test_realtime.py asserted, now targets here
    'realtime_command_age_us.p50': ('<=', 2000.0),
    'realtime_overload_command_age_us.p50': ('<=', 2000.0),
    'idle_all_in_one_cpu': ('<=', 0.15),   # issue 21 (the test of issue 11: < 0.75)
    'idle_all_in_one_rtf': ('~', 1.0),
    'all_in_one_unpaced_rtf': ('>=', 1.1),
}


# ---- machine -------------------------------------------------------------------------------
def _describe(tree):
    try:
        return subprocess.run(['git', 'describe', '--always', '--dirty'], cwd=tree,
                              capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ''


def machine():
    import importlib.metadata
    import mujoco
    import numpy
    model = platform.processor()
    try:
        model = next(line.split(':', 1)[1].strip() for line in open('/proc/cpuinfo')
                     if line.startswith('model name'))
    except (OSError, StopIteration):
        pass
    return {
        'cores': os.cpu_count(), 'cpu_model': model, 'machine': platform.machine(),
        'kernel': platform.release(), 'python': platform.python_version(),
        'rclpy': importlib.metadata.version('ros-jazzy-rclpy'),
        'rmw': os.environ.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp'),
        'mujoco': mujoco.__version__, 'numpy': numpy.__version__, 'commit': _describe(ROOT),
        'load_average_at_start': [round(v, 2) for v in os.getloadavg()],
    }


# ---- bare loop -----------------------------------------------------------------------------
def bench_bare(cfg):
    from bench_core import _bare_loop_steps_per_s
    from vsd_core import arm
    desc = arm.load_description()
    _bare_loop_steps_per_s(desc, 1000)                      # warm-up
    runs = [_bare_loop_steps_per_s(desc, cfg['bare_steps']) for _ in range(3)]
    return {'bare_loop_steps_per_s': round(statistics.median(runs))}


# ---- lockstep in one process ---------------------------------------------------------------
def _percentiles_us(samples_ns):
    import numpy as np
    if not samples_ns:
        return {'p50': None, 'p99': None, 'max': None}
    a = np.asarray(samples_ns, dtype=float) / 1e3
    p50, p99 = np.percentile(a, [50, 99])
    return {'p50': round(float(p50), 1), 'p99': round(float(p99), 1), 'max': round(float(a.max()), 1)}


def lockstep_inproc(kind, seconds, meter=False):
    """Fig. 2 scenario, the three nodes on one `kind` executor, for `seconds` of wall time;
    with `meter`, each node's step cost (bench/stepcost.py) too."""
    import rclpy
    from vsd_bringup.system import System
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    if meter:
        stepcost.install()
    try:
        system = System(param_files=[VSD, FIG2], context=ctx, executor=kind)
        system.run_until(0.05, timeout=60.0)              # set-point in, stepping
        sim = system.sim
        # Round trip: the sim publishes state k ... the sim accepts the command answering it
        # (controller and goal callbacks, the law and two DDS hops in between): the sim's hooks.
        sent, rtt = [0], []

        def published(ns):
            sent[0] = time.perf_counter_ns()

        def answered(ns):
            rtt.append(time.perf_counter_ns() - sent[0])
        sim.on_state_published, sim.on_command_answered = published, answered
        steps0, t0 = sim.stats['steps'], time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            system.run_until(system.sim_time + 0.25, timeout=120.0)
        elapsed, steps = time.perf_counter() - t0, sim.stats['steps'] - steps0
        system.close()
    finally:
        rclpy.try_shutdown(context=ctx)
        cost = stepcost.summary() if meter else {}
        stepcost.uninstall()
    return {'steps_per_s': round(steps / elapsed), 'round_trip_us': _percentiles_us(rtt[1:]), **cost}


def bench_inproc(cfg):
    out = {'lockstep_inproc_steps_per_s': {}, 'lockstep_inproc_round_trip_us': {}}
    for kind in ('events', 'single'):
        r = lockstep_inproc(kind, cfg['inproc_s'], meter=kind == 'events')
        out['lockstep_inproc_steps_per_s'][kind] = r.pop('steps_per_s')
        out['lockstep_inproc_round_trip_us'][kind] = r.pop('round_trip_us')
        out.update({f'lockstep_inproc_{k}': v for k, v in r.items()})
    out['lockstep_inproc_default_executor'] = 'events'
    out['lockstep_inproc_rtf'] = round(out['lockstep_inproc_steps_per_s']['events'] / 1000.0, 2)
    return out


# ---- the rclpy floor of the node set's message pattern ----------------------------------------
def bench_floor_section(cfg):
    """Rounds of (the node set in one process, then its floor), `floor_s` each; the ratio per
    round, its median: both sides of a ratio measured a few seconds apart on the same machine."""
    import rclpy
    import bench_floor
    from vsd_bringup.system import System
    ratios, nodeset, floors, pattern = [], [], [], None
    for _ in range(cfg['floor_rounds']):
        ctx = rclpy.Context()
        rclpy.init(context=ctx)
        try:
            system = System(param_files=[VSD, FIG2], context=ctx)
            system.run_until(0.05, timeout=60.0)
            pattern = pattern or bench_floor.capture(system, steps=1000)
            steps0, t0 = system.sim.stats['steps'], time.perf_counter()
            while time.perf_counter() - t0 < cfg['floor_s']:
                system.run_until(system.sim_time + 0.25, timeout=120.0)
            rate = (system.sim.stats['steps'] - steps0) / (time.perf_counter() - t0)
            model = system.sim.physics.model
            system.close()
        finally:
            rclpy.try_shutdown(context=ctx)
        base = bench_floor.floor(pattern, model, cfg['floor_s'])
        nodeset.append(rate)
        floors.append(base)
        ratios.append(rate / base)
    return {'lockstep_floor_steps_per_s': round(statistics.median(floors)),
            'lockstep_floor_nodeset_steps_per_s': round(statistics.median(nodeset)),
            'lockstep_vs_floor': round(statistics.median(ratios), 3),
            'lockstep_vs_floor_rounds': [round(r, 3) for r in ratios],
            'lockstep_messages_per_step': bench_floor.messages_per_step(pattern),
            'lockstep_message_pattern': bench_floor.table(pattern)}


# ---- processes -----------------------------------------------------------------------------
@contextlib.contextmanager
def _environ(env):
    """os.environ = `env` for the processes started inside (harness.Process copies it)."""
    saved = dict(os.environ)
    os.environ.clear()
    os.environ.update(env)
    try:
        yield
    finally:
        os.environ.clear()
        os.environ.update(saved)


class Processes:
    """Node executables started as `ros2 run` would (tests/harness.py), logs in a temp dir,
    SIGINT on exit; each measures its step cost into the temp dir (bench/stepcost.py)."""

    def __init__(self, tmp):
        self.tmp, self.procs = Path(tmp), []
        self.cost_dir = self.tmp / 'stepcost'
        self.cost_dir.mkdir(exist_ok=True)

    def start(self, pkg, exe, *args):
        with _environ(stepcost.environment(self.cost_dir)):
            p = Process(pkg, exe, args, self.tmp / f'{exe}-{len(self.procs)}.log')
        self.procs.append(p)
        return p

    def step_cost(self):
        """The step cost the stopped processes wrote (bench/stepcost.py), {} if none."""
        return stepcost.collect(self.cost_dir) if any(self.cost_dir.glob('*.json')) else {}

    def stop(self):
        for p in self.procs:             # all asked at once, then each waited for
            if p.popen.poll() is None:
                p.popen.send_signal(signal.SIGINT)
        for p in self.procs:
            p.stop()

    def logs(self):
        return '\n'.join(f'--- {Path(p.log_path).name}\n' + p.output[-2000:] for p in self.procs)


class StatusWatch:
    """Collects the sim's ~/status (SimStatus, ~1 Hz) with the wall time of arrival, and the
    controller's (ControllerStatus)."""

    def __init__(self):
        import rclpy
        from rclpy.experimental import EventsExecutor
        from vsd_msgs.msg import ControllerStatus, SimStatus
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node('bench_status', context=self.ctx)
        self.executor = EventsExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.status, self.controller = [], []
        self.node.create_subscription(SimStatus, 'sim/status',
                                      lambda m: self.status.append((time.monotonic(), m)), 10)
        self.node.create_subscription(ControllerStatus, 'controller/status', self.controller.append, 10)

    def spin_until(self, condition, timeout):
        return spin_until(self.executor, condition, timeout, step=0.1)

    def stepping_windows(self, n_windows, timeout):
        """Wait for the sim to step, skip one status window (start-up), then collect windows."""
        if not self.spin_until(lambda: any(m.steps > 0 for _, m in self.status), timeout):
            raise RuntimeError('the sim never stepped')
        first = len(self.status) + 1
        if not self.spin_until(lambda: len(self.status) > first + n_windows, n_windows * 3.0 + 10.0):
            raise RuntimeError(f'only {len(self.status) - first} status windows')
        return self.status[first:first + n_windows + 1]

    def close(self):
        import rclpy
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def _rate(windows):
    """(steps/s, real-time factor) between the first and last status of `windows`."""
    (t0, a), (t1, b) = windows[0], windows[-1]
    return (b.steps - a.steps) / (t1 - t0), (b.sim_time - a.sim_time) / (t1 - t0)


@contextlib.contextmanager
def processes_watched(prefix):
    """(Processes in a temp dir, StatusWatch); a RuntimeError gets the processes' logs, and
    the watch, the processes and the temp dir go on exit."""
    tmp = tempfile.mkdtemp(prefix=prefix)
    procs, watch = Processes(tmp), StatusWatch()
    try:
        yield procs, watch
    except RuntimeError as e:
        raise RuntimeError(f'{e}\n{procs.logs()}') from None
    finally:
        watch.close()
        procs.stop()
        shutil.rmtree(tmp, ignore_errors=True)


def lockstep_multiproc(seconds, with_goal, busy=None):
    """(steps/s, RTF, step cost) of lockstep as two processes (three `with_goal`); `busy`: a
    context of busy loops around it (the slow-machine emulation)."""
    tmp = tempfile.mkdtemp(prefix='vsd_bench_mp_')
    procs, watch = Processes(tmp), StatusWatch()
    try:
        with busy or contextlib.nullcontext():
            if with_goal:      # the Fig. 2 scenario, as the demo runs it
                ros = ['--ros-args', '--params-file', VSD, '--params-file', FIG2]
                procs.start('vsd_sim', 'sim_node', *ros)
                procs.start('vsd_controller', 'controller_node', *ros)
                procs.start('vsd_controller', 'goal_node', *ros)
            else:              # the controller holds the start pose: the same work per step
                ros = ['--ros-args', '--params-file', VSD]
                procs.start('vsd_sim', 'sim_node', *ros, *START_POSE)
                procs.start('vsd_controller', 'controller_node', *ros)
            windows = watch.stepping_windows(max(2, round(seconds)), 60.0)
            steps_per_s, rtf = _rate(windows)
    except RuntimeError as e:
        raise RuntimeError(f'{e}\n{procs.logs()}') from None
    finally:
        watch.close()
        procs.stop()
        cost = procs.step_cost()
        shutil.rmtree(tmp, ignore_errors=True)
    return round(steps_per_s), round(rtf, 2), cost


def bench_multiproc(cfg):
    steps, rtf, _ = lockstep_multiproc(cfg['multiproc_s'], with_goal=False)
    steps3, rtf3, cost = lockstep_multiproc(cfg['multiproc_s'], with_goal=True)
    return {'lockstep_multiproc_steps_per_s': steps, 'lockstep_multiproc_rtf': rtf,
            'lockstep_multiproc_with_goal_steps_per_s': steps3,
            'lockstep_multiproc_with_goal_rtf': rtf3,
            **{f'lockstep_multiproc_with_goal_{k}': v for k, v in cost.items()}}


# ---- real time -----------------------------------------------------------------------------
def _missing_stamps(path, topics, t0, t1):
    """Per topic, the 1 ms stamps in [t0, t1] (sim time, s) that are not in the bag."""
    import numpy as np
    from vsd_bag.reader import BagReader
    expected = set(range(round(t0 * 1e3), round(t1 * 1e3) + 1))
    missing = {}
    with BagReader(path) as r:
        for topic in topics:
            if topic not in r.topics:
                missing[topic] = expected
                continue
            _, cols = r.columns(topic, ['header.stamp.sec', 'header.stamp.nanosec'])
            ms = (cols['header.stamp.sec'].astype(np.int64) * 1000
                  + cols['header.stamp.nanosec'].astype(np.int64) // 1_000_000)
            missing[topic] = expected - set(ms.tolist())
    return missing


def timing_loop(seconds, priority=50, dt=1e-3):
    """The sim's 1 kHz timing loop (sleep, then spin to the deadline) with nothing to do:
    what this machine's scheduler allows, the physical limit of the real-time figures.
    Returns (lateness per cycle in s, missed cycles); SCHED_FIFO `priority` like the sim's."""
    from vsd_core.timing import periodic, set_fifo
    import threading
    late, missed = [], [0]

    def loop():
        set_fifo(priority)          # as the sim; normal scheduling where not permitted
        for _, (lateness, miss) in zip(range(round(seconds / dt)), periodic(dt)):
            missed[0] += miss
            late.append(lateness)
    t = threading.Thread(target=loop)
    t.start()
    t.join()
    return late, missed[0]


def _us(seconds):
    return round(1e6 * float(seconds), 1)


def realtime_run(cfg, seconds, busy=None, sim_params=()):
    """Sim (realtime), controller, goal and recorder as processes for `seconds` (+ start-up);
    `busy`: a context of busy loops from before the start to the end (overload, the slow
    machine); `sim_params`: more NAME:=VALUE for the sim."""
    import numpy as np
    tmp = tempfile.mkdtemp(prefix='vsd_bench_rt_')
    procs, watch = Processes(tmp), StatusWatch()
    bag = Path(tmp) / 'bag'
    try:
        with busy or contextlib.nullcontext():
            ros = ['--ros-args', '--params-file', VSD, '--params-file', FIG2]
            procs.start('vsd_bag', 'record', '-o', str(bag), '--no-parameters')
            procs.start('vsd_controller', 'controller_node', *ros)
            procs.start('vsd_controller', 'goal_node', *ros)
            procs.start('vsd_sim', 'sim_node', *ros, '-p', 'mode:=realtime',
                        *[a for kv in (*cfg.get('realtime_sim_params', ()), *sim_params) for a in ('-p', kv)])
            windows = watch.stepping_windows(max(2, round(seconds)), 60.0)
            controller = list(watch.controller)
    except RuntimeError as e:
        raise RuntimeError(f'{e}\n{procs.logs()}') from None
    finally:
        watch.close()
        procs.stop()
    cost = procs.step_cost()
    try:
        missing = _missing_stamps(bag, ['/joint_states', '/effort_command', '/controller/state'],
                                  windows[0][1].sim_time, windows[-1][1].sim_time)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    # The sim publishes a state every step, so a gap in joint_states is the recorder's; the
    # controller publishes a command and a state for each state it answers, so a stamp missing
    # from one of the two only is the recorder's, one missing from both is a state the
    # controller never answered (it did not get it, or rejected it).
    cmd, state = missing['/effort_command'], missing['/controller/state']
    stats = [m for _, m in windows[1:]]
    first, last = windows[0][1], windows[-1][1]
    _, rtf = _rate(windows)
    # Each ~/status window holds ~1000 periods: p50 = median of the windows' medians, p99 = the
    # worst window's p99 (an upper bound of the run's p99), max = the run's max.
    out = {
        'seconds': len(stats),
        'period_jitter_us': {'p50': _us(np.median([m.period_jitter_p50 for m in stats])),
                             'p99': _us(max(m.period_jitter_p99 for m in stats)),
                             'max': _us(max(m.period_jitter_max for m in stats))},
        'missed_cycles': int(last.missed_cycles - first.missed_cycles),
        'rtf': round(rtf, 3),
        'command_age_us': {'p50': _us(np.median([m.command_age_p50 for m in stats])),
                           'p99': _us(max(m.command_age_p99 for m in stats)),
                           'max': _us(max(m.command_age_max for m in stats))},
        'late_commands': int(last.late_commands - first.late_commands),
        'expired_steps': int(last.expired_steps - first.expired_steps),
        'skipped_states': int(last.skipped_states - first.skipped_states),
        'steps': int(last.steps - first.steps),
        'recorder_lost_messages': len(missing['/joint_states']) + len(cmd ^ state),
        'recorder_missing_by_topic': {t: len(v) for t, v in missing.items()},
        'unanswered_states': len(cmd & state),
        **cost,
    }
    steps = max(out['steps'], 1)     # the issue 21 targets are shares of the steps
    out['late_commands_pct'] = round(100.0 * out['late_commands'] / steps, 2)
    out['skipped_states_pct'] = round(100.0 * out['skipped_states'] / steps, 2)
    timed = [m for m in controller if m.states_answered > 0]
    if timed:
        out['controller_compute_us'] = {'p50': _us(np.median([m.compute_time_p50 for m in timed])),
                                        'p99': _us(max(m.compute_time_p99 for m in timed)),
                                        'max': _us(max(m.compute_time_max for m in timed))}
    return out


def paced_lockstep(seconds, rtf=1.0):
    """In-process lockstep (Fig. 2 YAML) paced at `rtf` for `seconds` of wall time: the factor
    reached (sim time / wall time)."""
    import rclpy
    from rclpy.parameter import Parameter
    from vsd_bringup.system import System
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        system = System(param_files=[VSD, FIG2], context=ctx,
                        overrides={'sim': [Parameter('real_time_factor', value=rtf)]})
        system.run_until(0.05, timeout=60.0)
        t0, s0 = time.perf_counter(), system.sim_time
        system.run_until(s0 + seconds * rtf, timeout=seconds * 10 + 60.0)
        reached = (system.sim_time - s0) / (time.perf_counter() - t0)
        system.close()
    finally:
        rclpy.try_shutdown(context=ctx)
    return round(reached, 3)


def bench_realtime(cfg):
    """1 kHz real time through the processes a user starts, with the recorder recording all;
    then the same under overload; then paced lockstep."""
    import numpy as np
    late, bare_missed = timing_loop(cfg['realtime_s'])
    bare_p50, bare_p99 = np.percentile(late, [50, 99]) * 1e6
    idle = realtime_run(cfg, cfg['realtime_s'])
    overload = realtime_run(cfg, cfg['overload_s'], busy=busy_loops(cfg['overload_s'] + 90.0))
    out = {f'realtime_{k}': v for k, v in idle.items()}
    out.update({
        'timing_loop_period_jitter_us': {'p50': round(float(bare_p50), 1), 'p99': round(float(bare_p99), 1),
                                         'max': round(1e6 * max(late), 1)},
        'timing_loop_missed_cycles': bare_missed,
        # the keys of the issue 7 layout
        'recorder_lost_messages': out.pop('realtime_recorder_lost_messages'),
        'recorder_missing_by_topic': out.pop('realtime_recorder_missing_by_topic'),
    })
    # issue 21: the step cost of each process, in the run a user's nodes make
    out.update({k: out.pop(f'realtime_{k}') for k in stepcost.KEYS if f'realtime_{k}' in out})
    out.update({f'realtime_overload_{k}': v for k, v in overload.items()})
    out['paced_rtf'] = paced_lockstep(cfg['paced_s'], 1.0)
    out['paced_rtf_asked'] = 1.0
    return out


def _loop_s(loops=3_000_000):
    t0 = time.perf_counter()
    x = 0
    for i in range(loops):
        x += i
    return time.perf_counter() - t0


def slowdown(n):
    """Wall time of a plain Python loop beside `n` busy loops per core / alone: how much slower
    the emulated machine is."""
    alone = _loop_s()
    with busy_loops(120.0, per_core=n):
        time.sleep(0.5)
        busy = _loop_s()
    return round(busy / alone, 2)


def bench_slow(cfg):
    """Issue 21 deliverable 4: two busy loops per core beside the nodes (each process gets about
    a third of a core: a machine ~3x slower): lockstep as three processes, then real time with
    the recorder (the sim's SCHED_FIFO off: equal priority)."""
    out = {'slow_busy_loops_per_core': 2, 'slow_factor': slowdown(2)}
    steps, rtf, _ = lockstep_multiproc(cfg['multiproc_s'], True, busy=busy_loops(cfg['multiproc_s'] + 90.0, per_core=2))
    out.update(slow_lockstep_3proc_steps_per_s=steps, slow_lockstep_3proc_rtf=rtf)
    rt = realtime_run(cfg, cfg['overload_s'], busy=busy_loops(cfg['overload_s'] + 90.0, per_core=2),
                      sim_params=['realtime_priority:=0'])
    out.update({f'slow_realtime_{k}': v for k, v in rt.items()})
    return out


# ---- idle all_in_one -----------------------------------------------------------------------
def _cpu_seconds(pid):
    """User + system CPU time of process `pid` (Linux /proc), s."""
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def all_in_one_run(seconds, *args):
    """all_in_one (production YAML, no goal, `args`) as a process for `seconds` once it steps:
    (cores' worth of CPU it used, sim time / wall time), from the sim's ~/status."""
    with processes_watched('vsd_bench_idle_') as (procs, watch):
        proc = procs.start('vsd_bringup', 'all_in_one', '--ros-args', '--params-file', VSD, *args)
        windows = watch.stepping_windows(1, 60.0)
        cpu0, wall0, sim0 = _cpu_seconds(proc.popen.pid), time.monotonic(), windows[-1][1].sim_time
        n = len(watch.status)
        watch.spin_until(lambda: time.monotonic() - wall0 >= seconds and len(watch.status) > n, seconds + 10.0)
        cpu1, (wall1, last) = _cpu_seconds(proc.popen.pid), watch.status[-1]
    wall = time.monotonic() - wall0
    return round((cpu1 - cpu0) / wall, 3), round((last.sim_time - sim0) / (wall1 - wall0), 3)


def bench_idle(cfg):
    cpu, rtf = all_in_one_run(cfg['idle_s'])
    unpaced_cpu, unpaced = all_in_one_run(cfg['idle_s'], '-p', 'real_time_factor:=0.0')
    # CPU per sim step (1 ms), us: the same work paced (bursts of ~5 steps, then a sleep) and
    # back to back; their ratio is what an idle core between bursts costs on this machine
    per_step = {'paced': round(1e3 * cpu / rtf, 1) if rtf else None,
                'unpaced': round(1e3 * unpaced_cpu / unpaced, 1) if unpaced else None}
    return {'idle_all_in_one_cpu': cpu, 'idle_all_in_one_rtf': rtf, 'all_in_one_unpaced_rtf': unpaced,
            'all_in_one_cpu_us_per_step': per_step}


# ---- the wake-up a publish pays ------------------------------------------------------------
def bench_wake(cfg):
    import bench_wake
    r = bench_wake.measure(n=cfg['wake_n'])
    return {'publish_cpu_us': {k: v for k, v in r.items() if isinstance(v, dict)},
            'publish_wake_cost_us': r['wake_cost_us']}


# ---- bags ----------------------------------------------------------------------------------
def bench_bag_section(cfg):
    try:
        import bench_bag
    except ImportError as e:    # vsd_bag's bench missing: the other figures still stand
        return {'bag_error': f'bench/bench_bag.py not importable: {e}'}
    tmp = Path(tempfile.mkdtemp(prefix='vsd_bench_bag_'))
    try:
        payloads, stamps = bench_bag.joint_state_payloads(cfg['raw_msgs'])
        raw = bench_bag.bench_raw_mcap(payloads, stamps, tmp)
        rec_rate, sent, got = bench_bag.bench_recorder(payloads[:cfg['recorder_msgs']], tmp)
        read_rate, read_total, _ = bench_bag.bench_analysis(cfg['analysis_msgs'], tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return {'recorder_msgs_per_s': round(rec_rate), 'raw_mcap_msgs_per_s': round(raw),
            'recorder_to_raw_mcap_ratio': round(rec_rate / raw, 3),
            'recorder_burst_lost_messages': sent - got,
            'analyze_msgs_per_s': round(read_rate), 'analyze_messages': read_total}


# ---- gain study ----------------------------------------------------------------------------
def bench_study_section(cfg):
    try:
        import bench_study
    except ImportError as e:    # vsd_study or Ray missing: the other figures still stand
        return {'study_error': f'bench/bench_study.py not importable: {e}'}
    return bench_study.measure(trials=cfg['study_trials'])


# ---- the main job ------------------------------------------------------------------------
def cpu_parallelism(n, loops=4_000_000):
    """How many cores' worth of CPU `n` processes got side by side just now: n x the time of a
    plain Python loop alone / the slowest of n of them at once (n on an idle machine; less when
    other work holds cores). The figure that tells whether `demo_parallel_speedup` could be n."""
    code = f'import time\nt = time.perf_counter()\nx = 0\nfor i in range({loops}): x += i\nprint(time.perf_counter() - t)\n'

    def run(k):
        procs = [subprocess.Popen([sys.executable, '-c', code], stdout=subprocess.PIPE, text=True)
                 for _ in range(k)]
        return max(float(p.communicate(timeout=300)[0]) for p in procs)
    alone = run(1)
    return round(n * alone / run(n), 2)



def bench_demo_section(cfg):
    """`demo` as `make demo` runs it (figures included), one run at a time and then --jobs = the
    cores, into a scratch directory: wall time of each, s."""
    from vsd_bringup import parallel, runs
    jobs = parallel.default_jobs()
    plan = cfg['demo_plan']
    names = None if plan is None else [r['name'] for r in runs.load_plan()][:plan[0]]
    args = [] if plan is None else ['--only', *names, '--duration', str(plan[1])]
    out = {'demo_jobs': jobs, 'demo_plan': 'config/demo.yaml' if plan is None else
           f"{', '.join(names)}, {plan[1]:g} s each"}
    for label, n in (('serial', 1), ('parallel', jobs)):
        if n > 1:
            out['demo_cpu_parallelism'] = cpu_parallelism(n)
        tmp = tempfile.mkdtemp(prefix='vsd_bench_demo_')
        try:
            t0 = time.monotonic()
            p = subprocess.run([str(ROOT / 'ros2_ws' / 'install' / 'vsd_bringup' / 'lib' / 'vsd_bringup' / 'demo'),
                                *args, '--jobs', str(n), '-o', tmp], capture_output=True, text=True,
                               timeout=3600)
            wall = time.monotonic() - t0
            if p.returncode != 0:
                raise RuntimeError(f'demo --jobs {n} failed (exit {p.returncode}):\n{p.stderr[-3000:]}')
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        out[f'demo_wall_s_{label}'] = round(wall, 1)
    out['demo_parallel_speedup'] = round(out['demo_wall_s_serial'] / out['demo_wall_s_parallel'], 2)
    return out


# ---- report --------------------------------------------------------------------------------
def _get(results, key):
    value = results
    for part in key.split('.'):
        if not isinstance(value, dict) or part not in value:
            return None
        value = value[part]
    return value


def _verdict(key, value):
    if key not in TARGETS or value is None:
        return ''
    op, target = TARGETS[key]
    ok = {'>=': value >= target, '<=': value <= target, '~': abs(value - target) <= 0.005}[op]
    return f"{'ok' if ok else 'SHORT'} (target {op} {target:g})"


def _rows():
    rows = [('bare loop, steps/s', 'bare_loop_steps_per_s')]
    for kind in ('events', 'single'):
        rows += [(f'lockstep in-process {kind}, steps/s', f'lockstep_inproc_steps_per_s.{kind}'),
                 (f'  round trip p50 / p99, us', (f'lockstep_inproc_round_trip_us.{kind}.p50',
                                                   f'lockstep_inproc_round_trip_us.{kind}.p99'))]
    rows += [
        ('lockstep in-process RTF (events)', 'lockstep_inproc_rtf'),
        ('rclpy floor of its message pattern, steps/s', 'lockstep_floor_steps_per_s'),
        ('  messages delivered per step', 'lockstep_messages_per_step'),
        ('  node set in the same rounds, steps/s', 'lockstep_floor_nodeset_steps_per_s'),
        ('lockstep_vs_floor (node set / floor)', 'lockstep_vs_floor'),
        ('ros_overhead_ratio (bare / in-process)', 'ros_overhead_ratio'),
        ('lockstep 2 processes, steps/s', 'lockstep_multiproc_steps_per_s'),
        ('lockstep 2 processes RTF', 'lockstep_multiproc_rtf'),
        ('lockstep 3 processes (+goal), steps/s', 'lockstep_multiproc_with_goal_steps_per_s'),
        ('real time 1 kHz: seconds measured', 'realtime_seconds'),
        ('  period jitter p50, us', 'realtime_period_jitter_us.p50'),
        ('  period jitter p99 (worst 1 s), us', 'realtime_period_jitter_us.p99'),
        ('  period jitter max, us', 'realtime_period_jitter_us.max'),
        ('  missed cycles', 'realtime_missed_cycles'),
        ('  RTF', 'realtime_rtf'),
        ('  bare timing loop p99 / max, us', ('timing_loop_period_jitter_us.p99',
                                             'timing_loop_period_jitter_us.max')),
        ('  bare timing loop missed cycles', 'timing_loop_missed_cycles'),
        ('  command age p50 (median of 1 s), us', 'realtime_command_age_us.p50'),
        ('  command age p99 (worst 1 s), us', 'realtime_command_age_us.p99'),
        ('  command age max, us', 'realtime_command_age_us.max'),
        ('  late commands / expired steps / skipped states', ('realtime_late_commands', 'realtime_expired_steps',
                                                               'realtime_skipped_states')),
        ('  controller compute p50 / p99, us', ('realtime_controller_compute_us.p50',
                                                'realtime_controller_compute_us.p99')),
        ('  recorder lost messages', 'recorder_lost_messages'),
        ('  states the controller did not answer', 'realtime_unanswered_states'),
        ('  late commands, % of steps', 'realtime_late_commands_pct'),
        ('  skipped states, % of steps', 'realtime_skipped_states_pct'),
        ('step cost (thread CPU per step), us: sim p50', 'step_cost_us.sim.p50'),
        ('  sim p99', 'step_cost_us.sim.p99'),
        ('  sim beyond mj_step p50', 'sim_beyond_mj_step_us.p50'),
        ('  controller p50', 'step_cost_us.controller.p50'),
        ('  controller p99', 'step_cost_us.controller.p99'),
        ('  goal p50 / p99', ('step_cost_us.goal.p50', 'step_cost_us.goal.p99')),
        ('  recorder p50 / p99 (its 3 callbacks)', ('step_cost_us.recorder.p50', 'step_cost_us.recorder.p99')),
        ('  in-process lockstep: sim / controller p50', ('lockstep_inproc_step_cost_us.sim.p50',
                                                         'lockstep_inproc_step_cost_us.controller.p50')),
        ('real time, busy loop on every core: seconds', 'realtime_overload_seconds'),
        ('  missed cycles / RTF', ('realtime_overload_missed_cycles', 'realtime_overload_rtf')),
        ('  command age p50 / p99, us', ('realtime_overload_command_age_us.p50',
                                          'realtime_overload_command_age_us.p99')),
        ('  command age max, us', 'realtime_overload_command_age_us.max'),
        ('  late commands / expired steps / skipped states', ('realtime_overload_late_commands',
                                                               'realtime_overload_expired_steps',
                                                               'realtime_overload_skipped_states')),
        ('  recorder lost messages', 'realtime_overload_recorder_lost_messages'),
        ('  late commands, % of steps', 'realtime_overload_late_commands_pct'),
        ('paced lockstep, factor reached (asked 1.0)', 'paced_rtf'),
        ('one publish, thread CPU p50, us: no reader / asleep after', ('publish_cpu_us.no_reader.p50',
                                                                     'publish_cpu_us.no_reader_after_sleep.p50')),
        ('  reader in another process, busy / asleep', ('publish_cpu_us.reader_awake.p50',
                                                        'publish_cpu_us.reader_asleep.p50')),
        ('  waking the reader, us per publish', 'publish_wake_cost_us'),
        ('3x slower (2 busy loops per core): factor', 'slow_factor'),
        ('  lockstep 3 processes RTF', 'slow_lockstep_3proc_rtf'),
        ('  real time: command age p99, us', 'slow_realtime_command_age_us.p99'),
        ('  real time: late commands, % of steps', 'slow_realtime_late_commands_pct'),
        ('  real time: skipped states, % of steps', 'slow_realtime_skipped_states_pct'),
        ('idle all_in_one (paced at 1), cores of CPU', 'idle_all_in_one_cpu'),
        ('  factor reached', 'idle_all_in_one_rtf'),
        ('  CPU per sim step, us: paced / unpaced', ('all_in_one_cpu_us_per_step.paced',
                                                      'all_in_one_cpu_us_per_step.unpaced')),
        ('all_in_one real_time_factor 0, factor reached', 'all_in_one_unpaced_rtf'),
        ('recorder, msgs/s', 'recorder_msgs_per_s'),
        ('raw MCAP writer, msgs/s', 'raw_mcap_msgs_per_s'),
        ('analysis read, msgs/s', 'analyze_msgs_per_s'),
        ('study trials/s, serial / Ray', ('study_trials_per_s.serial', 'study_trials_per_s.ray')),
        ('  serial, numpy reference law / compiled over it', ('study_trials_per_s.serial_reference',
                                                               'study_compiled_to_reference_ratio')),
        ('make demo wall, one run at a time, s', 'demo_wall_s_serial'),
        ('make demo wall, --jobs = cores, s', 'demo_wall_s_parallel'),
        ('  speed-up (serial / parallel)', 'demo_parallel_speedup'),
        ('  cores free for it (plain loops side by side)', 'demo_cpu_parallelism'),
    ]
    return rows


def _text(results, key):
    if isinstance(key, tuple):
        return ' / '.join('-' if v is None else f'{v:g}' for v in (_get(results, k) for k in key))
    v = _get(results, key)
    return '-' if v is None else (f'{v:,.0f}' if isinstance(v, (int, float)) and abs(v) >= 1000 else f'{v:g}')


def _cells(results):
    """(label, value text, baseline text, verdict) per row of the table; the baseline's
    column: the same figure of --baseline's tree in the same run ('' without one)."""
    base = results.get('baseline')
    for label, key in _rows():
        verdict = '' if isinstance(key, tuple) else _verdict(key, _get(results, key))
        yield label, _text(results, key), '' if base is None else _text(base, key), verdict


def _base_name(results):
    return results.get('baseline', {}).get('commit', 'baseline')


def _machine_line(results):
    m = results['machine']
    return (f"{m['cores']} cores {m['cpu_model']}, Python {m['python']}, rclpy {m['rclpy']}, "
            f"MuJoCo {m['mujoco']}; load average {m['load_average_at_start'][0]} at the start, "
            f"{m.get('load_average_at_end', ['?'])[0]} at the end; {results.get('started', '')}"
            f"{', --quick' if results.get('quick') else ''}")


def table(results):
    base = f'{_base_name(results)[:16]:>16s} ' if 'baseline' in results else ''
    lines = [f"{'figure':46s} {'value':>16s} {base} vs target", '-' * (80 + len(base))]
    lines += [f'{label:46s} {text:>16s} {f"{b:>16s} " if base else ""} {verdict}'
              for label, text, b, verdict in _cells(results)]
    return '\n'.join(lines + ['machine: ' + _machine_line(results)])


def markdown_table(results):
    base = 'baseline' in results
    head = f' {_base_name(results)} (same run) |' if base else ''
    lines = [f'| figure | value |{head} vs target |', f"| --- | ---: |{' ---: |' if base else ''} --- |"]
    lines += [f"| {label.strip()} | {text} |{f' {b} |' if base else ''} {verdict} |"
              for label, text, b, verdict in _cells(results)]
    return '\n'.join(lines + ['', f'Machine: {_machine_line(results)}.'])


# Not figures of the baseline's own (its run's bookkeeping)
_BASELINE_SKIP = ('quick', 'machine', 'realtime_sim_params', 'started', 'section_seconds',
                  'total_seconds', 'targets')
# The tree-specific environment a baseline run must not inherit (its with-env.sh sets its own)
_TREE_ENV = ('PYTHONPATH', 'AMENT_PREFIX_PATH', 'CMAKE_PREFIX_PATH', 'COLCON_PREFIX_PATH',
             'LD_LIBRARY_PATH', 'VIRTUAL_ENV', '_ROS_WHEELS_BOOTSTRAP_COMPLETE', stepcost.ENV)


def measure_baseline(tree, section, opts):
    """`section` measured in `tree` (another worktree, `make setup` done there) by this
    bench's code and meters, through the tree's own environment (scripts/with-env.sh)."""
    tree = Path(tree).resolve()
    env = {k: v for k, v in os.environ.items() if k not in _TREE_ENV}
    env['VSD_BENCH_TREE'] = str(tree)
    with tempfile.TemporaryDirectory(prefix='vsd_bench_base_') as tmp:
        out = Path(tmp) / 'baseline.json'
        cmd = [str(tree / 'scripts' / 'with-env.sh'), 'python', str(Path(__file__).resolve()),
               '--only', section, '--out', str(out), *(['--quick'] if opts.quick else []),
               *(['--realtime-seconds', str(opts.realtime_seconds)] if opts.realtime_seconds else []),
               *[a for kv in opts.sim_param for a in ('--sim-param', kv)]]
        p = subprocess.run(cmd, env=env, cwd=tree, capture_output=True, text=True, timeout=7200)
        if p.returncode != 0:
            return {f'{section}_error': p.stderr[-2000:]}
        data = json.loads(out.read_text())
    return {k: v for k, v in data.items() if k not in _BASELINE_SKIP}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--quick', action='store_true', help='short smoke of every figure (CI)')
    p.add_argument('--only', nargs='+', choices=SECTIONS, help='run only these sections')
    p.add_argument('--out', default=str(HERE / 'latest.json'))
    p.add_argument('--realtime-seconds', type=float, help='length of the real-time run, s')
    p.add_argument('--sim-param', action='append', default=[], metavar='NAME:=VALUE',
                   help='extra sim parameter for the real-time run (repeatable)')
    p.add_argument('--markdown', metavar='JSON', help='print the table of a results file as markdown and exit')
    p.add_argument('--baseline', metavar='TREE',
                   help='measure each section in this worktree too (an older commit, after `make setup` '
                        'there), right after this tree\'s: its figures beside, in the same run')
    opts = p.parse_args(argv)
    if opts.markdown:
        print(markdown_table(json.loads(Path(opts.markdown).read_text())))
        return 0
    cfg = dict(QUICK if opts.quick else FULL, realtime_sim_params=opts.sim_param)
    if opts.realtime_seconds:
        cfg['realtime_s'] = opts.realtime_seconds
    sections = opts.only or SECTIONS
    results = {'quick': opts.quick, 'machine': machine(), 'realtime_sim_params': opts.sim_param,
               'started': time.strftime('%Y-%m-%dT%H:%M:%S%z')}
    runners = {'bare': bench_bare, 'inproc': bench_inproc, 'floor': bench_floor_section,
               'multiproc': bench_multiproc, 'realtime': bench_realtime, 'wake': bench_wake,
               'idle': bench_idle,
               'slow': bench_slow,
               'bag': bench_bag_section,
               'study': bench_study_section, 'demo': bench_demo_section}
    t_start = time.monotonic()
    for name in sections:
        t0 = time.monotonic()
        print(f'bench: {name} ...', file=sys.stderr, flush=True)
        results.update(runners[name](cfg))
        if opts.baseline:
            print(f'bench: {name} (baseline {opts.baseline}) ...', file=sys.stderr, flush=True)
            base = results.setdefault('baseline', {'tree': opts.baseline, 'commit': _describe(opts.baseline)})
            base.update(measure_baseline(opts.baseline, name, opts))
        results.setdefault('section_seconds', {})[name] = round(time.monotonic() - t0, 1)
    for r in (results, results.get('baseline', {})):
        if 'bare_loop_steps_per_s' in r and 'lockstep_inproc_steps_per_s' in r:
            r['ros_overhead_ratio'] = round(
                r['bare_loop_steps_per_s'] / r['lockstep_inproc_steps_per_s']['events'], 2)
    results['machine']['load_average_at_end'] = [round(v, 2) for v in os.getloadavg()]
    results['total_seconds'] = round(time.monotonic() - t_start, 1)
    results['targets'] = {k: f'{op} {v:g}' for k, (op, v) in TARGETS.items()}
    print(table(results))
    Path(opts.out).write_text(json.dumps(results, indent=2) + '\n')
    print(f'wrote {opts.out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
