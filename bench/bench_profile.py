"""Where a lockstep step goes: a py-spy profile of the Fig. 2 scenario in one process (sim,
controller, goal on one EventsExecutor, as `lockstep_inproc`), its samples sorted into
node x stage (decode / checks / law / encode / publish / mj_step / other) and the executor
(rclpy's take and dispatch, Fast DDS, everything outside a node's 1 kHz callback). Issue 21's
map of the per-step work, printed as the markdown table of bench/README.md.

Run: scripts/with-env.sh python bench/bench_profile.py [--seconds 8] [--rate 500] [--json FILE]
     (py-spy from requirements.txt; ptrace of a child, as root or with ptrace_scope 0/1)
"""
import argparse
import collections
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = Path(os.environ.get('VSD_BENCH_TREE', HERE.parent))

# Which node a stack belongs to: the first of its frames (from the root) in one of these files
NODE_FILES = {'sim_node.py': 'sim', 'stepping.py': 'sim', 'controller_node.py': 'controller',
              'goal_node.py': 'goal'}
# The stage of a node's frame: the first frame from the leaf up that matches (method, file);
# py-spy names a method Class.method
STAGES = [
    ('status, tf', lambda f, p: f == '_publish_status' or p.endswith(('tf_publisher.py', 'frames.py'))),
    ('publish', lambda f, p: f == 'publish' and p.endswith('publisher.py')),
    ('mj_step', lambda f, p: 'mj_step' in f or (f == 'step' and p.endswith(('physics.py', 'fast.py')))),
    ('decode', lambda f, p: 'decode' in f or f in ('_read_state', '_values', 'header_stamp')
     or (f == 'command' and p.endswith('fast.py'))),
    ('encode', lambda f, p: 'encode' in f or (f == 'state' and p.endswith('fast.py')) or f == 'pack'),
    ('checks', lambda f, p: f in ('_too_old', 'on_command', 'for_step', 'offer') or p.endswith(('commands.py', 'command_age.py', 'latency.py'))),
    ('pacer', lambda f, p: p.endswith('timing.py')),
    ('law, FK (vsd_core)', lambda f, p: 'vsd_core/' in p or '/law' in p or 'fast_law' in p),
]


def _frames(stack):
    """[(function, file)] of a py-spy raw stack 'f1 (file:line);f2 (file:line);...'."""
    out = []
    for frame in stack.split(';'):
        name, _, where = frame.partition(' (')
        out.append((name.strip().rsplit('.', 1)[-1], where.rsplit(':', 1)[0]))
    return out


def classify(stack):
    """(node or 'executor', stage) of one sampled stack."""
    frames = _frames(stack)
    node = next((NODE_FILES[os.path.basename(p)] for _, p in frames if os.path.basename(p) in NODE_FILES), None)
    if node is None:
        return 'executor', ''
    for f, p in reversed(frames):
        for stage, match in STAGES:
            if match(f, p):
                return node, stage
    return node, 'other'


def profile(seconds, rate):
    """{(node, stage): samples} of `seconds` of the in-process lockstep under py-spy."""
    with tempfile.TemporaryDirectory(prefix='vsd_profile_') as tmp:
        out = Path(tmp) / 'stacks.txt'
        cmd = ['py-spy', 'record', '--format', 'raw', '--rate', str(rate), '--nonblocking',
               '-o', str(out), '--', sys.executable, __file__, '--run', str(seconds)]
        subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=seconds * 20 + 120)
        counts = collections.Counter()
        for line in out.read_text().splitlines():
            stack, _, n = line.rpartition(' ')
            if stack and n.isdigit() and 'run_until' in stack:    # the measured loop only
                counts[classify(stack)] += int(n)
    return counts


def run(seconds):
    """The workload: 0.3 s of sim time to settle, then `seconds` of wall time of lockstep."""
    import rclpy
    from vsd_bringup.system import System
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        system = System(param_files=[str(ROOT / 'config' / 'vsd.yaml'), str(ROOT / 'config' / 'fig2.yaml')],
                        context=ctx)
        system.run_until(0.3, timeout=120.0)
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            system.run_until(system.sim_time + 0.25, timeout=120.0)
        system.close()
    finally:
        rclpy.try_shutdown(context=ctx)


def table(counts):
    total = sum(counts.values()) or 1
    rows = ['| node | stage | share of the loop |', '| --- | --- | ---: |']
    for (node, stage), n in sorted(counts.items(), key=lambda kv: -kv[1]):
        rows.append(f'| {node} | {stage or "take, dispatch, DDS, timers"} | {100.0 * n / total:.1f} % |')
    per_node = collections.Counter()
    for (node, _), n in counts.items():
        per_node[node] += n
    rows.append('')
    rows.append('Per node: ' + ', '.join(f'{k} {100.0 * v / total:.0f} %' for k, v in per_node.most_common())
                + f' ({total} samples)')
    return '\n'.join(rows)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--seconds', type=float, default=8.0)
    p.add_argument('--rate', type=int, default=500, help='py-spy samples/s')
    p.add_argument('--json', help='also write {node/stage: samples} here')
    p.add_argument('--run', type=float, help=argparse.SUPPRESS)    # the profiled child
    opts = p.parse_args(argv)
    if opts.run:
        run(opts.run)
        return 0
    counts = profile(opts.seconds, opts.rate)
    print(table(counts))
    if opts.json:
        Path(opts.json).write_text(json.dumps({f'{n}/{s}': c for (n, s), c in counts.items()}, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
