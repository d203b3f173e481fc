"""The sim's per-step work alone (issue 21): a lockstep SimNode in this process (the paper's
arm, defaults) fed `effort_command` bytes answering each state, the thread CPU time of each
command's handling (decode, checks, command age, the step, the state's encoding and
publication, the pacer's and the TF publisher's checks), and of mj_step inside it
(bench/stepcost.py's meter), so the cost beyond mj_step stands apart from DDS delivery and
the other nodes. Works on any tree with its own `_on_command` (the 409c937 baseline too).

Run: scripts/with-env.sh python bench/bench_sim_step.py [--steps 5000]
     valgrind --tool=callgrind ... python bench/bench_sim_step.py --steps N   (instructions)
"""
import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import stepcost  # noqa: E402


def measure(steps=5000, warm=500):
    """{sim_step_us, sim_mj_step_us, sim_beyond_mj_step_us}: p50 / p99 over `steps` steps
    after `warm`, thread CPU time."""
    import rclpy
    from vsd_ros import wire
    from vsd_sim.sim_node import SimNode
    stepcost.install()
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        sim = SimNode(context=ctx)
        encode = wire.EffortCommandEncoder(sim.joint_names).encode
        handle = getattr(sim, '_on_raw_command', None)
        if handle is None:                   # before issue 21: decode, then the node's handler
            def handle(data):
                sim._on_command(sim._decode_command(data))
        d, cost = sim.physics.data, []
        for k in range(warm + steps):
            sec, nanosec = divmod(sim.awaiting_ns, 1_000_000_000)
            data = encode(sec, nanosec, (d.qfrc_bias + 0.5 * np.sin(k * 1e-2)).tolist())  # near hold
            t0 = time.thread_time_ns()
            handle(data)
            cost.append(time.thread_time_ns() - t0)
        sim.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
        parts = stepcost.summary()['step_cost_parts_us']
        stepcost.uninstall()
    a = np.asarray(cost[warm:], dtype=float) / 1e3
    p50, p99 = np.percentile(a, [50, 99])
    mj = parts.get('sim.mj_step', {'p50': 0.0, 'p99': 0.0})
    return {'sim_step_us': {'p50': round(float(p50), 2), 'p99': round(float(p99), 2)},
            'sim_mj_step_us': {'p50': mj['p50'], 'p99': mj['p99']},
            'sim_step_beyond_mj_step_us': {'p50': round(float(p50) - mj['p50'], 2)}}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--steps', type=int, default=5000)
    p.add_argument('--warm', type=int, default=500)
    opts = p.parse_args(argv)
    print(json.dumps(measure(opts.steps, opts.warm), indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
