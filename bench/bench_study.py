"""bench_study: gain-study throughput, serial against Ray with 2 workers in one run, Ray's
start-up time, and the cost model of a large study.

The same Latin-hypercube study (the Fig. 2 move, ``--duration`` s of sim time per trial, over
zeta_p, zeta_o, omega_p/omega_o and the start's self-motion) runs once serially in this process
and once on a fresh local Ray with ``--workers`` CPUs; both tables must hold the same numbers.
Figures: ``study_trials_per_s`` {serial, ray} (finished trials / wall time of the run, Ray's
start-up excluded), their ratio, ``study_trials_per_s.serial_reference`` (the serial run again
with the numpy reference law, VsdLaw, instead of the compiled FastLaw the study runs) and
``study_compiled_to_reference_ratio`` (reference wall / compiled wall), ``ray_startup_s``
(``ray.init`` of a local instance), ``study_trial_cost_s`` (serial wall per trial) and the cost
model of a 10^5-trial study: ``trial cost x trials / workers`` (+ start-up), for a few cluster
sizes.

With ``--nodes`` (default on; ``--no-nodes`` skips it) the same study also runs through the CLI
with ``--address`` on a real Ray cluster on this machine (tests/ray_cluster.py: `ray start`
processes, token authentication on, one CPU per node), first of one node, then of two:
``study_trials_per_s.nodes_1`` / ``nodes_2`` (finished trials / wall time between the first and
the last row, so the driver's and the nodes' start-up are left out), their ratio, and the
driver's start-up with the node checks (``cluster_startup_s``). Both tables equal the serial one.

Run: scripts/with-env.sh python bench/bench_study.py [--trials 40] [--duration 2] [--out FILE]
"""
import argparse
import json
import os
import re
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / 'tests'))
STUDY = {
    'name': 'bench', 'arm': 'paper', 'scenarios': ['fig2'],
    'parameters': {'zeta_p': {'range': [0.1, 1.5], 'scale': 'log'},
                   'zeta_o': {'range': [0.1, 1.5], 'scale': 'log'},
                   'ratio': {'range': [0.3, 3.0], 'scale': 'log'},
                   'self_motion_deg': {'range': [-40.0, 150.0]}},
}


def measure(trials=40, duration=2.0, workers=2, big=100_000, big_duration=4.0):
    import yaml
    from vsd_study import execute, spec, table
    tmp = Path(tempfile.mkdtemp(prefix='vsd_bench_study_'))
    doc = dict(STUDY, duration=duration, sampler={'kind': 'lhs', 'trials': trials, 'seed': 7})
    (tmp / 'study.yaml').write_text(yaml.safe_dump(doc, sort_keys=False))
    study = spec.load_study(tmp / 'study.yaml')

    t0 = time.perf_counter()
    execute.run_study(study, tmp / 'serial.csv', execute.SerialExecutor(), progress=False)
    serial_s = time.perf_counter() - t0
    reference_s = _serial_reference(study, tmp / 'reference.csv')

    t0 = time.perf_counter()
    ex = execute.RayExecutor(workers=workers)
    startup = time.perf_counter() - t0
    try:
        t1 = time.perf_counter()
        execute.run_study(study, tmp / 'ray.csv', ex, progress=False)
        ray_s = time.perf_counter() - t1
        used = ex.workers
    finally:
        ex.close()
    strip = lambda rows: {r['key']: {k: v for k, v in r.items() if k not in ('wall_s', 'node')} for r in rows}  # noqa: E731
    same = strip(table.read(tmp / 'serial.csv')[1]) == strip(table.read(tmp / 'ray.csv')[1])
    cost = serial_s / trials                              # one core, one trial of `duration`
    per_big = cost * big_duration / duration              # runner time scales with sim time
    model = {str(n): round(per_big * big / n + startup, 1) for n in (2, 32, 256)}
    return {
        'study_trials': trials, 'study_trial_duration_s': duration, 'study_workers': used,
        'study_trials_per_s': {'serial': round(trials / serial_s, 2), 'ray': round(trials / ray_s, 2),
                               'serial_reference': None if reference_s is None else round(trials / reference_s, 2)},
        'study_ray_to_serial_ratio': round(serial_s / ray_s, 2),
        'study_compiled_to_reference_ratio': None if reference_s is None else round(reference_s / serial_s, 2),
        'ray_startup_s': round(startup, 2),
        'study_trial_cost_s': round(cost, 4),
        'study_serial_equals_ray': same,
        'study_cost_model': {'trials': big, 'trial_duration_s': big_duration,
                             'trial_cost_s': round(per_big, 4),
                             'wall_s_by_workers': model},
    }


def _serial_reference(study, out):
    """Wall time (s) of the same serial study with the numpy reference law (VsdLaw) in every
    trial instead of the compiled FastLaw (vsd_study.trial.LAW); None in a tree whose study runs
    the reference already (no trial.LAW: an older commit measured with --baseline)."""
    from vsd_controller.law import VsdLaw
    from vsd_study import execute, trial
    if not hasattr(trial, 'LAW'):
        return None
    compiled, trial.LAW = trial.LAW, VsdLaw
    try:
        t0 = time.perf_counter()
        execute.run_study(study, out, execute.SerialExecutor(), progress=False)
        return time.perf_counter() - t0
    finally:
        trial.LAW = compiled


def measure_nodes(trials=40, duration=2.0):
    """``study_trials_per_s`` of the CLI with --address on a cluster of 1, then 2 nodes (one CPU
    each), in this run; the tables must equal the serial one."""
    import subprocess
    import yaml
    import ray_cluster
    from vsd_study import execute, spec, table
    tmp = Path(tempfile.mkdtemp(prefix='vsd_bench_nodes_'))
    doc = dict(STUDY, duration=duration, sampler={'kind': 'lhs', 'trials': trials, 'seed': 7})
    (tmp / 'study.yaml').write_text(yaml.safe_dump(doc, sort_keys=False))
    study = spec.load_study(tmp / 'study.yaml')
    execute.run_study(study, tmp / 'serial.csv', execute.SerialExecutor(), progress=False)
    strip = lambda rows: {r['key']: {k: v for k, v in r.items() if k not in ('wall_s', 'node')} for r in rows}  # noqa: E731
    serial = strip(table.read(tmp / 'serial.csv')[1])
    out = {'study_trials_per_s': {}, 'cluster_startup_s': {}, 'nodes_equal_serial': True, 'nodes_used': {}}
    with ray_cluster.Cluster(head_cpus=1) as c:
        for n in (1, 2):
            if n == 2:
                c.add_node(1)
            c.wait_nodes(n)
            r = subprocess.run([sys.executable, '-m', 'vsd_study.cli', 'run', str(tmp / 'study.yaml'),
                                '--address', c.address, '-o', str(tmp / f'nodes{n}'), '--no-analysis'],
                               env=c.env, capture_output=True, text=True, timeout=1800)
            if r.returncode != 0:
                raise RuntimeError(r.stdout + r.stderr)
            # The CLI's own figures: its start-up (connect, ship the code, check every node) and
            # the run's wall time after it (its last line: "..., 12.3 s").
            startup = float(re.search(r'started in ([0-9.]+) s', r.stderr).group(1))
            wall = float(re.search(r', ([0-9.]+) s$', r.stdout.strip().splitlines()[-1]).group(1))
            rows = table.read(tmp / f'nodes{n}' / 'results.csv')[1]
            out['study_trials_per_s'][f'nodes_{n}'] = round(len(rows) / wall, 2)
            out['cluster_startup_s'][f'nodes_{n}'] = round(startup, 2)
            out['nodes_used'][f'nodes_{n}'] = len({r['node'] for r in rows})
            out['nodes_equal_serial'] &= strip(rows) == serial
    tps = out['study_trials_per_s']
    out['study_nodes_2_to_1_ratio'] = round(tps['nodes_2'] / tps['nodes_1'], 2)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--trials', type=int, default=40)
    ap.add_argument('--duration', type=float, default=2.0, help='sim time per trial, s')
    ap.add_argument('--workers', type=int, default=2)
    ap.add_argument('--out', default=str(HERE / 'study.json'))
    ap.add_argument('--no-nodes', dest='nodes', action='store_false', help='skip the 1- and 2-node cluster runs')
    args = ap.parse_args(argv)
    r = measure(args.trials, args.duration, args.workers)
    if args.nodes:
        nodes = measure_nodes(args.trials, args.duration)
        r['study_trials_per_s'].update(nodes.pop('study_trials_per_s'))
        r.update(nodes)
    r['load_average_at_end'] = [round(v, 2) for v in os.getloadavg()]
    for k, v in r.items():
        print(f'{k:28s} {v}')
    Path(args.out).write_text(json.dumps(r, indent=2) + '\n')
    return 0 if r['study_serial_equals_ray'] and r.get('nodes_equal_serial', True) else 1


if __name__ == '__main__':
    sys.exit(main())
