"""What one publish costs the publisher, in thread CPU time, by what its reader is doing (issue 21).

The real-time step costs (`step_cost_us` in bench.py) are several times the same callbacks'
cost in the in-process lockstep. This probe isolates the part the nodes' code cannot change:
one `effort_command` (EffortCommand, CDR bytes, as the controller publishes it) published
  no_reader      with no subscriber at all (rclpy + rmw + Fast DDS's write, nothing delivered),
                 back to back and (no_reader_after_sleep) once per `gap_s`: a cold cache alone
  reader_awake   back to back to a subscriber in another process, which is then busy taking
  reader_asleep  once per `gap_s` (1 ms: the 1 kHz of the nodes) to the same subscriber, which
                 sleeps in its executor's wait in between: the write also wakes it
(`time.thread_time_ns` around `publish` in this process; p50 / p99 over `n` publishes).
`wake_cost_us` = (reader_asleep - reader_awake) - (no_reader_after_sleep - no_reader), p50s: the price of waking a sleeping process from the
publishing thread (Fast DDS's shared-memory notification, the futex wake and, on a VM, the
interrupt to an idle virtual CPU): every 1 kHz publish of the real-time node set pays it once
per reader process that is asleep, and a step has three (`joint_states` to controller, goal and
recorder; `effort_command` to sim and recorder; `controller/state` to the recorder).

Run: scripts/with-env.sh python bench/bench_wake.py [--n 3000] [--gap 0.001]   (prints JSON)
"""
import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

READER = r'''
import sys, rclpy
from rclpy.executors import ExternalShutdownException
from vsd_msgs.msg import EffortCommand
rclpy.init()
node = rclpy.create_node('vsd_bench_wake_reader')
node.create_subscription(EffortCommand, 'vsd_bench_wake', lambda data: None, 10, raw=True)
from rclpy.experimental import EventsExecutor
ex = EventsExecutor(); ex.add_node(node)
print('ready', flush=True)
try:
    while rclpy.ok():
        ex.spin_once(timeout_sec=0.1)
except (KeyboardInterrupt, ExternalShutdownException):
    pass
'''


def _stats(samples_ns):
    a = np.asarray(samples_ns, dtype=float) * 1e-3
    return {'p50': round(float(np.percentile(a, 50)), 1), 'p99': round(float(np.percentile(a, 99)), 1)}


def _publishes(pub, data, n, gap_s):
    clock, out = time.thread_time_ns, []
    for _ in range(n):
        if gap_s:
            time.sleep(gap_s)
        t0 = clock()
        pub.publish(data)
        out.append(clock() - t0)
    return _stats(out[n // 10:])


def measure(n=3000, gap_s=0.001, timeout=30.0):
    import rclpy
    from rclpy.serialization import serialize_message
    from vsd_msgs.msg import EffortCommand
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    reader = None
    try:
        node = rclpy.create_node('vsd_bench_wake_writer', context=ctx)
        pub = node.create_publisher(EffortCommand, 'vsd_bench_wake', 10)
        msg = EffortCommand()
        msg.effort = [0.0] * 7
        data = serialize_message(msg)
        out = {'no_reader': _publishes(pub, data, n, 0.0),
               'no_reader_after_sleep': _publishes(pub, data, n, gap_s)}
        reader = subprocess.Popen([sys.executable, '-c', READER], stdout=subprocess.PIPE, text=True,
                                  env=os.environ.copy())
        if reader.stdout.readline().strip() != 'ready':
            raise RuntimeError('bench_wake: the reader process did not start')
        deadline = time.monotonic() + timeout
        while pub.get_subscription_count() < 1:
            if time.monotonic() > deadline:
                raise RuntimeError(f'bench_wake: the reader did not match within {timeout} s')
            time.sleep(0.05)
        time.sleep(0.5)                     # matched both ways (the reader's side too)
        out['reader_awake'] = _publishes(pub, data, n, 0.0)
        out['reader_asleep'] = _publishes(pub, data, n, gap_s)
        out['reader_awake_again'] = _publishes(pub, data, n, 0.0)
        # beyond what a sleep before the publish costs by itself (cold caches): the wake-up
        out['wake_cost_us'] = round(out['reader_asleep']['p50'] - out['reader_awake']['p50']
                                    - (out['no_reader_after_sleep']['p50'] - out['no_reader']['p50']), 1)
        out['gap_s'] = gap_s
        return out
    finally:
        if reader is not None:
            reader.terminate()
            try:
                reader.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                reader.kill()
        rclpy.try_shutdown(context=ctx)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--n', type=int, default=3000)
    ap.add_argument('--gap', type=float, default=0.001, help='s between publishes to the sleeping reader')
    args = ap.parse_args(argv)
    print(json.dumps(measure(args.n, args.gap), indent=1))


if __name__ == '__main__':
    main()
