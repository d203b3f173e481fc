"""The `main()` of every vsd executable: arguments, init, construct, spin, shut down, exit status.

    def main(args=None):
        return run_node(SimNode, args)          # ros2/examples' talker, in one line

Bad arguments (unknown options, ROS arguments rcl cannot parse such as a broken
`--params-file`) print the usage and exit 2; bad parameters or a missing/broken arm description
log one FATAL line (`cannot start: <reason>`) and exit 2; an executable's own failure (a bag
that cannot be written or read) is one line `<prog>: <reason>` on stderr and exit 1.

Signals: rclpy starts without its signal handlers and Ctrl-C / SIGTERM only ask to stop
(`vsd_ros.signals`); the spin loop ends between two executor turns, never inside a callback.

rclpy 7.1.6's EventsExecutor.spin() busy-waits without running callbacks in these wheels
(observed here), as does spin_until_future_complete() without a timeout; with one it works and
dispatches in C++ without returning to Python between events (a spin_once() loop does), so a
process of several nodes spins that, in 1 s turns, on a future a 0.1 s steady timer completes
when a stop is asked or the context shuts down (the timer's Python callback is also where a
signal's Python handler gets to run while the loop waits); a one-node process spins spin_once().
"""
import argparse
import contextlib
import gc
import os
import re
import sys

import rclpy
import yaml
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from vsd_ros import params
from vsd_ros.signals import STOP_DEADLINE, stop_on_signals

ROS_EPILOG = ('ROS arguments follow --ros-args, e.g. -p NAME:=VALUE, --params-file FILE, '
              '-r FROM:=TO; the parameters: ros2 param describe <node> <name>.')
# What a bad start-up raises: the parameter tables (ValueError), rclpy's type checks
# (ParameterException), a missing or malformed arm description (OSError, YAMLError), an
# initial pose the IK cannot reach and rcl itself (RuntimeError).
START_ERRORS = (ValueError, RuntimeError, OSError, yaml.YAMLError,
                rclpy.exceptions.ParameterException)


def rcl_reason(exc):
    """rcl's error text without its source locations (', at /path/file.c:123')."""
    return re.sub(r',? at [^\s,]+:\d+', '', str(exc)).strip()


def parse_node_args(parser, argv):
    """Parse the non-ROS part of `argv` (argv[0] = program) with `parser`; a usage error
    (exit 2) for unknown arguments and for ROS arguments that rcl rejects."""
    for path in params.missing_params_files(argv):   # rcl says only "Error opening YAML file"
        parser.error(f'--params-file {path}: no such file')
    try:
        own = rclpy.utilities.remove_ros_args(argv)[1:]
    except RuntimeError as e:          # rclpy's RCLInvalidROSArgsError
        parser.error(f'invalid ROS arguments: {rcl_reason(e)}')
    return parser.parse_args(own)


def node_parser(prog, description, **kwargs):
    """An ArgumentParser with the ROS-arguments epilog; `description`: a module docstring
    (its first paragraph is used)."""
    return argparse.ArgumentParser(prog=prog, description=(description or '').split('\n\n')[0],
                                   epilog=ROS_EPILOG, **kwargs)


def make_executor(context=None):
    """The executor of every vsd process: rclpy's EventsExecutor (~5x the
    SingleThreadedExecutor in lockstep, DESIGN §6)."""
    from rclpy.experimental import EventsExecutor
    return EventsExecutor(context=context)


def tool_node(name):
    """``(node, executor)`` of a command-line tool (echo, param) inside :func:`session`: a node
    without parameter services of its own, on the vsd executor."""
    node = rclpy.create_node(name, start_parameter_services=False)
    executor = make_executor()
    executor.add_node(node)
    return node, executor


def absolute(name):
    """A topic or node name in the root namespace: ``sim/status`` -> ``/sim/status``."""
    return name if name.startswith('/') else f'/{name}'


STOP_CHECK_PERIOD = 0.1     # s of wall time: how soon a stop request or a shutdown ends the spin


def spin_forever(executor, context=None, stop=None):
    """Run `executor` until `stop` (a `vsd_ros.signals.StopRequest`: SIGINT/SIGTERM) is set,
    or the context shuts down; each check falls between two callbacks. Several nodes on one
    executor (all_in_one): on a future a steady timer of the first node completes (every
    STOP_CHECK_PERIOD s), ~25 % more lockstep steps/s than spin_once turns (issue 21)."""
    nodes = list(executor.get_nodes())
    if len(nodes) < 2:
        # One node: spin_once turns, measured no slower (A/B in one session, issue 21: three
        # processes in lockstep 3.4-3.8 k steps/s this way, 3.2-3.3 k on the future)
        try:
            while rclpy.ok(context=context) and not stop:
                executor.spin_once(timeout_sec=STOP_CHECK_PERIOD)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        return
    done = Future()

    def check():
        if (stop or not rclpy.ok(context=context)) and not done.done():
            done.set_result(True)
    try:
        spin_until_done(executor, done, nodes[0], check, STOP_CHECK_PERIOD)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass


def spin_until_done(executor, done, node, check, period):
    """Spin `executor` until the future `done` completes, dispatching in C++ between Python
    callbacks; `check()` runs now and every `period` s of wall time (a steady timer of `node`)
    and may complete it (a stop, a deadline). In 1 s turns: without a timeout rclpy 7.1.6's
    EventsExecutor busy-waits (seen here). The timer goes with the call."""
    timer = node.create_timer(period, check, clock=Clock(clock_type=ClockType.STEADY_TIME))
    try:
        check()
        while not done.done():
            executor.spin_until_future_complete(done, timeout_sec=1.0)
    finally:
        if node.context.ok():            # after a shutdown the timer went with the context
            node.destroy_timer(timer)


@contextlib.contextmanager
def session(argv):
    """rclpy.init(argv) without rclpy's signal handlers; yields the stop request that SIGINT /
    SIGTERM set (`vsd_ros.signals`); shuts rclpy down at the end. For programs that run their
    own loop (send_goal); executables that spin nodes use :func:`run`."""
    with stop_on_signals(deadline=STOP_DEADLINE) as stop:
        rclpy.init(args=list(argv), signal_handler_options=SignalHandlerOptions.NO)
        try:
            yield stop
        finally:
            rclpy.try_shutdown()


def run(start, name, args=None, parser=None, failures=(), opts=None):
    """Run one executable: parse `args` (the whole command line, program first; default
    sys.argv) with `parser`, rclpy.init without signal handlers, `start(opts)`, spin, close.

    `start(opts)` returns what to spin: an rclpy Node (spun on an EventsExecutor, its
    `param_specs` checked against the parameters given), or an object with `executor` and
    `close()` (`vsd_bringup.system.System`). `failures`: exception types that are the
    program's own failure at start-up, while spinning or on closing: `<prog>: <reason>` on
    stderr and exit 1. A target with an `error` attribute that is set after closing (a
    recorder whose writes failed) exits 1 the same way. `opts`: the arguments already parsed
    (then `parser` is not used). Returns the exit status."""
    argv = list(sys.argv if args is None else args)
    prog = os.path.basename(argv[0]) if argv else name
    if opts is None:
        opts = parse_node_args(parser or node_parser(prog, ''), argv)
    code = 0
    with stop_on_signals(deadline=STOP_DEADLINE) as stop:    # Ctrl-C ends the spin loop, never a callback
        try:
            rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
            target = start(opts)
        except failures as e:
            print(f'{prog}: {e}', file=sys.stderr)
            rclpy.try_shutdown()
            return 1
        except START_ERRORS as e:
            rclpy.logging.get_logger(name).fatal(f'cannot start: {rcl_reason(e)}')
            rclpy.try_shutdown()
            return 2
        executor = getattr(target, 'executor', None)
        own_executor = executor is None
        if own_executor:
            # A misspelled parameter or node key is said, not dropped (rclpy drops it
            # silently); System says it for its nodes itself.
            if hasattr(target, 'param_specs'):
                params.warn_undeclared(target.get_logger(), [(target, target.param_specs)], argv)
            executor = make_executor()
            executor.add_node(target)
        gc.freeze()     # set-up objects out of the collector: no long GC pauses at 1 kHz (DESIGN §6)
        try:
            spin_forever(executor, stop=stop)
        except failures as e:
            print(f'{prog}: {e}', file=sys.stderr)
            code = 1
        finally:
            try:
                if own_executor:
                    executor.shutdown(timeout_sec=1.0)
                    target.destroy_node()
                else:
                    target.close()
            except failures as e:
                print(f'{prog}: {e}', file=sys.stderr)
                code = 1
            if getattr(target, 'error', None) is not None and code == 0:
                print(f'{prog}: {target.error}', file=sys.stderr)   # e.g. a write error stopped it
                code = 1
            rclpy.try_shutdown()
    return code


def run_node(node_class, args=None, name=None, parser=None):
    """`run` for an executable that is one node: `node_class()` after rclpy.init. `name`
    (default `node_class.node_name`) names the logger of a failed start; the usage text is the
    first paragraph of the node module's docstring."""
    name = name or getattr(node_class, 'node_name', node_class.__name__)
    if parser is None:
        argv = sys.argv if args is None else args
        prog = os.path.basename(argv[0]) if argv else name
        parser = node_parser(prog, sys.modules[node_class.__module__].__doc__)
    return run(lambda opts: node_class(), name, args, parser)
