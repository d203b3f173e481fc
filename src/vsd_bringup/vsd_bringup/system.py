"""The vsd nodes composed in one process on one executor (ros2/examples `composed.py` style).

    system = System(param_files=['config/vsd.yaml', 'config/fig2.yaml'])
    system.run_until(5.0)          # sim time, s
    system.close()

Each node reads its own section of the parameter files (keyed by node name), exactly as
`--ros-args --params-file` does for separate processes; `overrides` adds per-node
`rclpy.parameter.Parameter`s on top. Tests pass `context=` for an isolated graph.
"""
from __future__ import annotations

import gc
import sys
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.task import Future

from vsd_controller.controller_node import ControllerNode
from vsd_controller.goal_node import GoalNode
from vsd_ros import params
from vsd_ros.run import make_executor as events_executor, spin_until_done
from vsd_sim.sim_node import SimNode

EXECUTORS = ('events', 'single')
CHECK_PERIOD = 0.05    # s of wall time: how often run_until looks at its timeouts and a stop


def make_executor(kind, context):
    """`events` (rclpy.experimental.EventsExecutor, ~5x faster in lockstep) or `single`."""
    if kind == 'events':
        return events_executor(context)
    if kind == 'single':
        return SingleThreadedExecutor(context=context)
    raise ValueError(f'executor must be one of {EXECUTORS}, got {kind!r}')


class System:
    """sim + controller + goal (+ any extra nodes) in one executor.

    `stop`: anything that turns true when the run must end (a `vsd_ros.signals.StopRequest`
    after Ctrl-C); `spin_until` and `run_until` then raise KeyboardInterrupt between two
    executor turns, never inside a callback. `sim_defaults`: other defaults of sim parameters
    (name -> value) that the parameter files and overrides still override.
    """

    def __init__(self, param_files=(), overrides=None, context=None, executor='events',
                 extra_nodes=(), stop=None, sim_defaults=None):
        self.stop = stop
        self.context = context
        self._own_context = context is None
        if self._own_context:
            self.context = rclpy.Context()
            rclpy.init(context=self.context)
        overrides = overrides or {}
        cli = ['--ros-args'] + [a for f in param_files for a in ('--params-file', str(f))]
        kw = dict(context=self.context, cli_args=cli)
        self.sim = SimNode(defaults=sim_defaults, parameter_overrides=overrides.get('sim', []), **kw)
        self.controller = ControllerNode(parameter_overrides=overrides.get('controller', []), **kw)
        self.goal = GoalNode(parameter_overrides=overrides.get('goal', []), **kw)
        self.nodes = [self.sim, self.controller, self.goal]
        # The sim owns time (DESIGN §3): beside it, in one process, the controller and the goal
        # node follow its /clock unless a parameter file or -p says use_sim_time themselves.
        for node in (self.controller, self.goal):
            if 'use_sim_time' not in (getattr(node, '_parameter_overrides', None) or {}):
                node.set_parameters([Parameter('use_sim_time', value=True)])
        # A misspelled parameter or node key is said, not dropped (rclpy drops it silently).
        params.warn_undeclared(rclpy.logging.get_logger('params'),
                               [(n, n.param_specs) for n in self.nodes], list(sys.argv) + cli)
        self.executor = make_executor(executor, self.context)
        for node in self.nodes + list(extra_nodes):
            self.add_node(node)
        # Set-up garbage is frozen so the collector does not walk it during the run
        # (DESIGN §6: 30 ms GC pauses otherwise).
        gc.collect()
        gc.freeze()

    def add_node(self, node):
        if node not in self.nodes:
            self.nodes.append(node)
        self.executor.add_node(node)

    @property
    def sim_time(self):
        return self.sim.physics.time

    def spin_until(self, condition, timeout):
        """Spin until `condition()` or `timeout` s of wall time; return condition()."""
        deadline = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > deadline:
                return condition()
            self.spin_once()
        return True

    def spin_once(self):
        """One executor turn of at most 50 ms; KeyboardInterrupt if `stop` is set."""
        if self.stop:
            raise KeyboardInterrupt('stop requested')
        self.executor.spin_once(timeout_sec=0.05)

    def run_until(self, t_end, timeout=600.0, progress=None, stall_timeout=None):
        """Spin until sim time reaches `t_end` s; raise TimeoutError after `timeout` s wall,
        or after `stall_timeout` s wall without sim time advancing, with what the nodes saw.

        `progress(sim_time)` is called about every 0.5 s of wall time if given. The run ends
        right after the sim publishes its state at `t_end` (where a check after every executor
        turn would end it, without a Python turn per event: the EventsExecutor dispatches in C++
        inside spin_until_future_complete); the wall-time rules, `progress` and a stop request
        are looked at by a steady timer every CHECK_PERIOD s.
        """
        if self.stop:
            raise KeyboardInterrupt('stop requested')
        done, failure = Future(), []
        now = time.monotonic()
        deadline, report = now + timeout, [now]
        last = [self.sim.physics.time, now]        # sim time, when it last changed (wall)
        previous = self.sim.on_state_published

        def reached():
            return self.sim.physics.time >= t_end - 1e-12

        def published(ns):
            if previous is not None:
                previous(ns)
            if reached() and not done.done():
                done.set_result(True)

        def check():
            now, t = time.monotonic(), self.sim.physics.time
            if t != last[0]:
                last[:] = [t, now]
            if self.stop:
                failure.append(KeyboardInterrupt('stop requested'))
            elif now > deadline:
                failure.append(TimeoutError(f'sim time {t:.3f} s < {t_end} s after {timeout} s wall; '
                                            + self.diagnosis()))
            elif stall_timeout is not None and now - last[1] > stall_timeout:
                failure.append(TimeoutError(f'sim time stuck at t = {last[0]:.3f} s for {stall_timeout:g} s wall; '
                                            + self.diagnosis()))
            elif progress is not None and now >= report[0]:
                progress(t)
                report[0] = now + 0.5
            if (failure or reached()) and not done.done():
                done.set_result(not failure)

        self.sim.on_state_published = published
        try:
            spin_until_done(self.executor, done, self.sim, check, CHECK_PERIOD)
        finally:
            self.sim.on_state_published = previous
        if failure:
            raise failure[0]
        if progress is not None:
            progress(self.sim.physics.time)

    def diagnosis(self):
        """What the nodes counted, to name the cause of a stuck run."""
        st, ct = self.sim.stats, self.controller.counts
        cause = ''
        if st['stale_commands']:
            cause = (f" {st['stale_commands']} effort_command(s) answered other states than this sim's: "
                     'another controller or sim on this DDS domain?')
        elif not ct['answered']:
            cause = ' the controller answered no state (no set-point yet, with wait_for_setpoint?)'
        return (f"sim: {st['steps']} steps, {st['published_states']} states published, "
                f"{st['stale_commands']} stale and {st['rejected_commands']} rejected commands, "
                f"{st['command_timeouts']} command timeouts; controller: {ct['answered']} states "
                f"answered, {ct['rejected_states']} rejected; goal: {self.goal.counts['accepted']} "
                f"set-points accepted.{cause}")

    def close(self):
        self.executor.shutdown()
        for node in self.nodes:
            node.destroy_node()
        gc.unfreeze()
        if self._own_context:
            rclpy.try_shutdown(context=self.context)
