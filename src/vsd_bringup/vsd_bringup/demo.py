"""demo: the paper's experiments end to end through the real nodes, recorded, analyzed, reported.

For each run of `config/demo.yaml`, in a process of its own on a DDS domain of its own, as
many side by side as there are cores (`--jobs`): the sim, controller and goal nodes and the
recorder (lockstep, one executor, the sim starts paused until the recorder has subscribed), the
bag to `bags/<name>/`, `analyze` of it; then `bags/report.md` (+ `report.json`, figures) that
lists each claim of the paper with our numbers and a verdict. Lockstep runs are deterministic:
the same command on the same machine gives the same numbers (wall-clock figures aside).
This module is the command line; the jobs are `vsd_bringup.parallel` (the processes, their
progress and deadlines), `vsd_bringup.worker` (one run), `vsd_bringup.runs` (run and record),
`vsd_bag.analyze` (each bag, read once), `vsd_bringup.claims` (the verdicts) and
`vsd_bringup.report` (the report).

  demo                       # every run of config/demo.yaml, then the report
  demo --only fig2-quaternion --duration 3
  demo --jobs 1              # one run at a time
  demo --list
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import rclpy

from vsd_bag import analyze
from vsd_bag.paths import default_bag_dir
from vsd_bringup import claims as claims_mod, domain, parallel, report as report_mod, runs as runs_mod
from vsd_core.arm import default_config_dir
from vsd_ros.signals import stop_on_signals


def main(argv=None):
    """The `demo` executable; the nodes' log levels it quiets are restored on return (so an
    in-process caller, e.g. a test, keeps its INFO lines)."""
    quiet = ('sim', 'controller', 'goal', 'recorder', 'params')
    levels = {n: rclpy.logging.get_logger_effective_level(n) for n in quiet}
    try:
        return _main(argv, quiet)
    finally:
        for n, level in levels.items():
            rclpy.logging.set_logger_level(n, level)


def _main(argv, quiet):
    ap = argparse.ArgumentParser(prog='demo', description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 2)[2])
    ap.add_argument('--only', nargs='+', metavar='RUN', help='run only these (see --list)')
    ap.add_argument('--duration', type=float, help='sim time of every run, s (default: the plan\'s)')
    ap.add_argument('--plan', help='the run list (default: config/demo.yaml)')
    ap.add_argument('-o', '--output', help='bags directory (default: <repo>/bags)')
    ap.add_argument('--list', action='store_true', help='list the runs and exit')
    ap.add_argument('--no-figures', action='store_true')
    ap.add_argument('--verbose', action='store_true', help="show the nodes' INFO logs")
    ap.add_argument('-j', '--jobs', type=int, metavar='N',
                    help=f'runs at a time, each a process of its own (default: the cores, '
                         f'{parallel.default_jobs()} here)')
    ap.add_argument('--domain-id', type=int, metavar='N',
                    help=f'DDS domain of the runs, one at a time (default: each run a free one of '
                         f'{domain.DEMO_DOMAINS.start}-{domain.DEMO_DOMAINS.stop - 1}; or ${domain.ENV})')
    args = ap.parse_args(argv)
    if args.duration is not None and not args.duration > 0:
        ap.error('--duration must be > 0')
    if args.jobs is not None and args.jobs < 1:
        ap.error('--jobs must be >= 1')
    if args.domain_id is not None and not 0 <= args.domain_id <= 232:
        ap.error('--domain-id must be in 0-232')
    plan = runs_mod.load_plan(args.plan)
    if not args.verbose:
        for name in quiet:
            rclpy.logging.set_logger_level(name, rclpy.logging.LoggingSeverity.WARN)
    if args.list:
        for r in plan:
            print(f"{r['name']:<30} {r['duration']:5g} s  {r['what']}")
        return 0
    if args.only:
        unknown = set(args.only) - {r['name'] for r in plan}
        if unknown:
            ap.error(f"unknown run(s) {sorted(unknown)}; --list shows them")
        plan = [r for r in plan if r['name'] in args.only]
    out = Path(args.output) if args.output else default_bag_dir()
    out.mkdir(parents=True, exist_ok=True)
    config_dir = Path(args.plan).parent if args.plan else Path(default_config_dir())
    full_plan = runs_mod.load_plan(args.plan)
    domain_id = args.domain_id
    if domain_id is None and os.environ.get(domain.ENV, '').strip():
        domain_id = int(os.environ[domain.ENV])
    jobs = 1 if domain_id is not None else min(args.jobs or parallel.default_jobs(), len(plan))
    t_start = time.monotonic()
    print(f'demo: {claims_mod.count(len(plan), "run")} into {out}, {jobs} at a time, each on a DDS domain of its own'
          + (f' ({domain_id}: one at a time)' if domain_id is not None else ''), file=sys.stderr)
    try:
        # Ctrl-C stops every run between two executor turns: their bags are closed complete.
        with stop_on_signals() as stop:
            done = parallel.run_all(plan, out, config_dir, args.duration, jobs=jobs,
                                    domain_id=domain_id, stop=stop, figures=not args.no_figures,
                                    verbose=args.verbose)
    except KeyboardInterrupt:
        print(f'\ndemo: interrupted; the bags in {out} are complete up to that moment',
              file=sys.stderr)
        return 130
    except (parallel.RunFailed, domain.DomainBusy) as exc:
        print(f'demo: {exc}', file=sys.stderr)
        return 1
    results = {r['name']: {'run': done[r['name']]['run'], 'wall': done[r['name']]['wall'], 'what': r['what'],
                           'duration': float(args.duration or r['duration'])} for r in plan}
    if 'fig4_5-quaternion' in results and 'fig4_5-euler_zyx' in results:
        analyze.write_report([results['fig4_5-quaternion']['run'], results['fig4_5-euler_zyx']['run']],
                             out / 'fig4_5-compare', make_figures=not args.no_figures)
    claims = claims_mod.judge({n: r['run'] for n, r in results.items()}, plan)
    partial = report_mod.partial_text(full_plan, plan, args.duration)
    report = report_mod.write_report(results, claims, out, config_dir, partial)
    print(f'\ndemo: {claims_mod.count(len(results), "run")} in {time.monotonic() - t_start:.0f} s; report: {report}'
          + (f' (partial: {partial})' if partial else ''))
    for c in claims:
        print(f"- {c['verdict'].split(':')[0].split(';')[0]}: {c['claim']}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
