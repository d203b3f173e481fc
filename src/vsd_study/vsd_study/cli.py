"""study: gain studies of the vsd law, run on Ray (ROS-free).

  study run config/study_fig2.yaml                 # local Ray on every core, into bags/study/fig2/
  study run STUDY.yaml --workers 2 -o DIR          # results.csv + analysis in DIR
  study run STUDY.yaml --address HEAD:6379         # an existing Ray cluster
  study run STUDY.yaml --serial                    # in this process, no Ray
  study run STUDY.yaml --trials 12                 # a quick look: 12 trials into <name>_trials12/
  study check STUDY.yaml                           # validate, count the trials, run nothing
  study analyze DIR [--study STUDY.yaml]           # maps, Pareto front, answer.md from DIR/results.csv

An interrupted run (Ctrl-C) keeps every finished trial; the same command resumes it.
Exit status: 0 done, 2 invalid study file, range, table or unreachable --address, 130 interrupted.
"""
import argparse
import shutil
import sys
from pathlib import Path

from vsd_bag.paths import default_bag_dir
from vsd_study import execute, spec
from vsd_study.table import TableError

RESULTS = 'results.csv'


def _out_dir(args, study):
    if args.output:
        return Path(args.output)
    suffix = f'_trials{args.trials}' if getattr(args, 'trials', None) else ''   # not mixed with the full study
    return default_bag_dir() / 'study' / (study.name + suffix)


def _copy_study(args, study, out):
    """The results keep the file they ran (with ``--trials``: its sampler's trials replaced)."""
    target = out / 'study.yaml'
    if getattr(args, 'trials', None):
        import yaml
        doc = yaml.safe_load(Path(study.path).read_text(encoding='utf-8'))
        doc['sampler'] = {**doc['sampler'], 'trials': args.trials}
        target.write_text(f'# {study.path} with --trials {args.trials}\n'
                          + yaml.safe_dump(doc, sort_keys=False), encoding='utf-8')
    elif Path(study.path).resolve() != target.resolve():
        shutil.copyfile(study.path, target)


def cmd_check(args):
    study = spec.load_study(args.study, trials=args.trials)
    n = study.sampler.trials if study.sampler.kind == 'optuna' else study.trial_count() * len(study.scenarios)
    print(f'{study.path}: {study.name}: {n} trials of {study.duration:g} s ({study.sampler.kind}), scenarios '
          f'{[s.name for s in study.scenarios]}, parameters {study.parameter_names}, arm {study.arm_label}')
    return 0


def cmd_run(args):
    study = spec.load_study(args.study, trials=args.trials)
    out = _out_dir(args, study)
    out.mkdir(parents=True, exist_ok=True)
    _copy_study(args, study, out)
    # Nothing left to run (a finished or committed table): no Ray to start, only the analysis.
    serial = args.serial or (not args.address and execute.remaining(study, out / RESULTS) == 0)
    executor = (execute.SerialExecutor() if serial
                else execute.RayExecutor(workers=args.workers, address=args.address))
    try:
        if not serial:
            print(f'study: Ray with {executor.workers} workers, started in {executor.startup_s:.1f} s',
                  file=sys.stderr)
        summary = execute.run_study(study, out / RESULTS, executor, progress=not args.quiet)
    finally:
        executor.close()
    print(f'study {study.name}: {summary["run"]} trials run ({summary["failed"]} failed), '
          f'{summary["resumed"]} already in {out / RESULTS}, {summary["wall_s"]:.1f} s')
    if summary.get('best'):
        print(f'best: {summary["best"]}')
    if not args.no_analysis:
        return cmd_analyze(argparse.Namespace(results=str(out), study=str(out / 'study.yaml'),
                                              no_figures=args.no_figures))
    return 0


def cmd_analyze(args):
    from vsd_study import analysis
    path = Path(args.results)
    csv = path / RESULTS if path.is_dir() else path
    out = csv.parent
    study_file = Path(args.study) if args.study else out / 'study.yaml'
    report = analysis.write_analysis(csv, out, study_file if study_file.is_file() else None,
                                     make_figures=not args.no_figures)
    print(f'analysis: {report}')
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(prog='study', description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    sub = ap.add_subparsers(dest='cmd', required=True)
    run = sub.add_parser('run', help='run a study (resumes from the table in the output directory)')
    run.add_argument('study', help='the study file (YAML)')
    run.add_argument('-o', '--output', help='output directory (default: <repo>/bags/study/<name>)')
    run.add_argument('--workers', type=int, help='local Ray: CPUs to use (default: all cores)')
    run.add_argument('--address', help='join the Ray cluster at HOST:PORT (or "auto") instead of a local Ray')
    run.add_argument('--serial', action='store_true', help='run in this process, without Ray')
    run.add_argument('--trials', type=int, help='instead of the file\'s sampler.trials (a quick look: '
                                                'default output <name>_trials<N>)')
    run.add_argument('--quiet', action='store_true', help='no progress line')
    run.add_argument('--no-analysis', action='store_true', help='only the results table')
    run.add_argument('--no-figures', action='store_true')
    check = sub.add_parser('check', help='validate a study file and count its trials')
    check.add_argument('study')
    check.add_argument('--trials', type=int, help='instead of the file\'s sampler.trials')
    an = sub.add_parser('analyze', help='maps, Pareto front and the written answer of a results table')
    an.add_argument('results', help='a results directory or its results.csv')
    an.add_argument('--study', help='the study file (default: study.yaml beside the results)')
    an.add_argument('--no-figures', action='store_true')
    args = ap.parse_args(argv)
    if getattr(args, 'workers', None) is not None and args.workers < 1:
        ap.error('--workers must be >= 1')
    if getattr(args, 'serial', False) and (args.address or args.workers):
        ap.error('--serial runs without Ray: drop --address/--workers')
    try:
        return {'run': cmd_run, 'check': cmd_check, 'analyze': cmd_analyze}[args.cmd](args)
    except (spec.StudyError, TableError, execute.ExecutionError) as exc:
        print(f'study: error: {exc}', file=sys.stderr)
        return 2
    except execute.Interrupted as exc:
        print(f'\nstudy: {exc}', file=sys.stderr)
        return 130


if __name__ == '__main__':
    sys.exit(main())
