#!/usr/bin/env python3
"""`make mutants`: plant plausible bugs one at a time and check that the tests catch them.

Each entry of `tests/mutants.yaml` names a source file, a piece of its text (`find`, which must
occur exactly once), the bug that replaces it (`replace`) and the tests that should catch it.
The mutants are applied to a scratch copy of the repository, never to this one: the tracked (and
untracked, not ignored) files are copied to a temporary directory together with
`ros2_ws/install` (the colcon install the tests import; `.venv` is shared through a symlink),
and each mutation is written into both the scratch `src/` file and its copy in the scratch
install, so no rebuild is needed. The selected tests first run once unmutated (they must pass,
or nothing below means anything), then once per mutant with `pytest -x`. A mutant is *killed*
when its tests fail, *survives* when they pass. Survivors the list marks `harmless:` (with the
reason) are reported as such; any other survivor makes the run fail.

Usage (from the repository root, in the workspace environment: `make mutants`):
    scripts/with-env.sh python scripts/mutants.py [--only ID ...] [--tests TEST ...] [--keep]
    scripts/with-env.sh python scripts/mutants.py --check      # the list still fits the code
    scripts/with-env.sh python scripts/mutants.py --list       # ids and tests

Writes `tests/MUTANTS.md` and `tests/mutants.json` (the latest run) unless `--only` is given
or `--out` says elsewhere. Exit status: 0 all mutants killed or harmless, 1 an unexplained
survivor or a failing baseline, 2 the list does not fit the code (a `find` text is missing or
not unique, a test file is missing, a mutant does not compile).
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
LIST = ROOT / 'tests' / 'mutants.yaml'
PY_SITE = Path('lib') / f'python{sys.version_info[0]}.{sys.version_info[1]}' / 'site-packages'
# Environment entries the parent's workspace set-up points at its own install: the scratch
# copy's scripts/with-env.sh sets them afresh.
WORKSPACE_ENV = ('AMENT_PREFIX_PATH', 'CMAKE_PREFIX_PATH', 'COLCON_PREFIX_PATH', 'PYTHONPATH',
                 'LD_LIBRARY_PATH', 'ROS_PACKAGE_PATH', 'COLCON_CURRENT_PREFIX')
FIELDS = {'id', 'what', 'file', 'find', 'replace', 'tests', 'harmless'}


class ListError(Exception):
    """The mutation list does not fit the code."""


def load(path=LIST):
    """The entries of the list, as dicts; raises ListError on a malformed entry."""
    with open(path, encoding='utf-8') as f:
        entries = yaml.safe_load(f) or []
    problems, seen = [], set()
    for k, e in enumerate(entries):
        name = e.get('id', f'entry {k}') if isinstance(e, dict) else f'entry {k}'
        if not isinstance(e, dict):
            problems.append(f'{name}: not a mapping')
            continue
        missing = {'id', 'what', 'file', 'find', 'replace', 'tests'} - set(e)
        unknown = set(e) - FIELDS
        if missing or unknown:
            problems.append(f'{name}: missing {sorted(missing)}, unknown {sorted(unknown)}')
            continue
        if e['id'] in seen:
            problems.append(f"{name}: duplicate id")
        seen.add(e['id'])
        if not isinstance(e['tests'], list) or not e['tests']:
            problems.append(f'{name}: tests must be a non-empty list')
    if problems:
        raise ListError('\n'.join(problems))
    return entries


def install_path(root, rel):
    """`src/<pkg>/<pkg>/mod.py` -> its copy in `<root>/ros2_ws/install/<pkg>/lib/.../<pkg>/mod.py`;
    a C extension's `src/<pkg>/<pkg>/_mod.c` -> the installed `_mod.<abi>.so` built from it."""
    parts = Path(rel).parts
    if len(parts) < 4 or parts[0] != 'src' or parts[1] != parts[2]:
        raise ListError(f'{rel}: not a module of an ament_python package (src/<pkg>/<pkg>/...)')
    path = root / 'ros2_ws' / 'install' / parts[1] / PY_SITE / Path(*parts[2:])
    if path.suffix == '.c':
        path = path.with_name(path.stem + sysconfig.get_config_var('EXT_SUFFIX'))
    return path


def build_extension(root, rel, target):
    """Compile the package of the C file `rel` (its setup.py's ext_modules) in the scratch
    copy `root` and put the extension built from `rel` at `target` (its installed path).
    Raises ListError with the compiler's message if it does not compile."""
    pkg_dir = root / Path(rel).parts[0] / Path(rel).parts[1]
    with tempfile.TemporaryDirectory(prefix='vsd-mutant-build-') as tmp:
        r = subprocess.run([sys.executable, 'setup.py', '-q', 'build_ext', '--build-lib', tmp,
                            '--build-temp', os.path.join(tmp, 'temp')], cwd=pkg_dir,
                           capture_output=True, text=True, env=child_env())
        built = Path(tmp) / target.relative_to(target.parents[1])
        if r.returncode != 0 or not built.is_file():
            raise ListError(f'{rel}: the mutant does not compile: {(r.stderr or r.stdout).strip()[-400:]}')
        shutil.copy2(built, target)


def check(entries, root=ROOT, installed=True):
    """Every `find` occurs exactly once in its file, every mutant compiles, every test file
    exists, and (with `installed`) the install holds the same text as src. Raises ListError."""
    problems = []
    for e in entries:
        path = root / e['file']
        if not path.is_file():
            problems.append(f"{e['id']}: no file {e['file']}")
            continue
        text = path.read_text(encoding='utf-8')
        n = text.count(e['find'])
        if n != 1:
            problems.append(f"{e['id']}: the text to mutate occurs {n} times in {e['file']} "
                            f"(expected once; update tests/mutants.yaml): {e['find']!r}")
            continue
        if e['replace'] == e['find']:
            problems.append(f"{e['id']}: replace equals find")
        mutated = text.replace(e['find'], e['replace'])
        try:
            if path.suffix == '.py':
                compile(mutated, str(path), 'exec')
        except SyntaxError as exc:
            problems.append(f"{e['id']}: the mutant does not compile: {exc}")
        if installed:
            try:
                copy = install_path(root, e['file'])
            except ListError as exc:
                problems.append(f"{e['id']}: {exc}")
                continue
            if path.suffix == '.c':      # compiled when the mutant is applied
                if not copy.is_file() or copy.stat().st_mtime < path.stat().st_mtime:
                    problems.append(f"{e['id']}: {copy.relative_to(root)} is missing or older than "
                                    f"{e['file']}: run make setup first")
            elif not copy.is_file() or copy.read_text(encoding='utf-8') != text:
                problems.append(f"{e['id']}: {copy.relative_to(root)} differs from {e['file']}: "
                                'run make setup first')
        for test in e['tests']:
            test_file = root / test.split('::')[0]
            if not test_file.is_file():
                problems.append(f"{e['id']}: no test file {test.split('::')[0]}")
            elif '::' in test:
                func = test.split('::')[-1].split('[')[0]
                if not re.search(rf'^\s*def {re.escape(func)}\(', test_file.read_text(encoding='utf-8'), re.M):
                    problems.append(f"{e['id']}: no test {func} in {test.split('::')[0]}")
    if problems:
        raise ListError('\n'.join(problems))


def make_scratch(dest):
    """Copy the repository's files and its colcon install into `dest`; share `.venv`."""
    files = subprocess.run(['git', 'ls-files', '-z', '--cached', '--others', '--exclude-standard'],
                           cwd=ROOT, check=True, capture_output=True).stdout.split(b'\0')
    for name in files:
        if not name:
            continue
        src = ROOT / os.fsdecode(name)
        if not src.is_file():
            continue        # deleted in the work tree but still in the index
        target = dest / os.fsdecode(name)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, target, follow_symlinks=False)
    shutil.copytree(ROOT / 'ros2_ws' / 'install', dest / 'ros2_ws' / 'install', symlinks=True)
    (dest / '.venv').symlink_to(ROOT / '.venv')


_slowness = []


def child_env():
    env = {k: v for k, v in os.environ.items() if k not in WORKSPACE_ENV}
    env['PYTHONDONTWRITEBYTECODE'] = '1'   # no stale bytecode of a mutant can outlive it
    # Domain 101, outside the 1-100 a test session takes from its pid (conftest.py): a `make test`
    # beside `make mutants` cannot hear a mutant's nodes (seen: a goal/status of another run)
    env.setdefault('VSD_TEST_DOMAIN_ID', '101')
    if 'VSD_TEST_SLOWNESS' not in env:
        # The machine timed once (unmutated), not in every pytest run (~1 s each): the
        # tests' deadlines scale by it (tests/harness.py).
        if not _slowness:
            sys.path.insert(0, str(ROOT / 'tests'))
            import harness
            _slowness.append(f'{harness.measure_slowness()[0]:.3f}')
        env['VSD_TEST_SLOWNESS'] = _slowness[0]
    return env


def drop_bytecode(path):
    cache = path.parent / '__pycache__'
    for pyc in cache.glob(f'{path.stem}.*.pyc'):
        pyc.unlink()


def run_tests(scratch, tests, timeout):
    """(outcome, seconds, detail): 'passed', 'failed', 'error' (collection) or 'timeout'."""
    cmd = [str(scratch / 'scripts' / 'with-env.sh'), 'python', '-m', 'pytest', '-x', '-q',
           '-p', 'no:cacheprovider', '--no-header', '-rfE', *tests]
    t0 = time.monotonic()
    try:
        r = subprocess.run(cmd, cwd=scratch, env=child_env(), capture_output=True, text=True,
                           timeout=timeout)
    except subprocess.TimeoutExpired:
        return 'timeout', time.monotonic() - t0, f'no result within {timeout} s'
    seconds = time.monotonic() - t0
    out = r.stdout + r.stderr
    failed = re.findall(r'^(?:FAILED|ERROR) (\S+)', out, re.M)
    if r.returncode == 0:
        return 'passed', seconds, ''
    if r.returncode == 1:
        return 'failed', seconds, failed[0] if failed else out.strip().splitlines()[-1]
    tail = out.strip().splitlines()[-3:]
    return 'error', seconds, (failed[0] if failed else ' / '.join(tail))


class Mutant:
    """Applies one entry to the scratch copy (src file and its installed copy) and undoes it.
    A C file's mutant is compiled into the scratch install's extension (and undone by
    restoring the extension's bytes)."""

    def __init__(self, scratch, entry):
        self.entry = entry
        self.scratch = scratch
        self.paths = [scratch / entry['file'], install_path(scratch, entry['file'])]
        self.saved = []

    def __enter__(self):
        if self.paths[0].suffix == '.c':
            src, ext = self.paths
            text = src.read_text(encoding='utf-8')
            self.saved = [(src, text, src.stat())]
            self.binary = (ext, ext.read_bytes(), ext.stat())
            src.write_text(text.replace(self.entry['find'], self.entry['replace']), encoding='utf-8')
            try:
                build_extension(self.scratch, self.entry['file'], ext)
            except ListError:
                self.__exit__()
                raise
            return self
        self.binary = None
        for p in self.paths:
            text, st = p.read_text(encoding='utf-8'), p.stat()
            self.saved.append((p, text, st))
            p.write_text(text.replace(self.entry['find'], self.entry['replace']), encoding='utf-8')
            drop_bytecode(p)
        return self

    def __exit__(self, *exc):
        if self.binary is not None:
            ext, data, st = self.binary
            ext.write_bytes(data)
            os.utime(ext, ns=(st.st_atime_ns, st.st_mtime_ns))
        for p, text, st in self.saved:
            p.write_text(text, encoding='utf-8')
            os.utime(p, ns=(st.st_atime_ns, st.st_mtime_ns))
            drop_bytecode(p)


def _cell(text):
    return str(text).replace('|', '\\|')     # a markdown table cell


def report_md(results, meta):
    killed = [r for r in results if r['outcome'] == 'killed']
    harmless = [r for r in results if r['outcome'] == 'survived (harmless)']
    bad = [r for r in results if r['outcome'] == 'SURVIVED']
    lines = ['# Mutation check (`make mutants`)', '',
             '<!-- written by scripts/mutants.py; the list is tests/mutants.yaml -->', '',
             f"{meta['date']}, commit `{meta['commit']}`, {meta['machine']}; "
             f"{meta['seconds']:.0f} s in all ({meta['baseline_seconds']:.0f} s of it the "
             f"unmutated baseline), load average {meta['load_start']} at the start, "
             f"{meta['load_end']} at the end.", '',
             f"**Mutation score: {len(killed)} of {len(results)} killed** "
             f"({100.0 * len(killed) / max(len(results), 1):.0f} %); "
             f"{len(harmless)} survive as harmless{' (reasons below)' if harmless else ''}, "
             f"{len(bad)} unexplained.", '',
             '| id | planted bug | file | outcome | caught by | s |', '| --- | --- | --- | --- | --- | ---: |']
    for r in results:
        by = r['detail'] if r['outcome'] == 'killed' else ''
        lines.append(f"| `{r['id']}` | {_cell(r['what'])} | `{r['file'].split('/')[-1]}` | {r['outcome']} "
                     f"| {_cell(by)} | {r['seconds']:.1f} |")
    if harmless or bad:
        lines += ['', '## Survivors', '']
        for r in harmless + bad:
            reason = r.get('harmless') or 'NOT EXPLAINED: a test is missing'
            lines.append(f"- `{r['id']}` ({r['what']}): {reason}")
    return '\n'.join(lines) + '\n'


def git(*args):
    r = subprocess.run(['git', *args], cwd=ROOT, capture_output=True, text=True)
    return r.stdout.strip()


def main(argv=None):
    ap = argparse.ArgumentParser(prog='mutants', description=__doc__.split('\n\n')[0])
    ap.add_argument('--only', nargs='+', metavar='ID', help='run these mutants only')
    ap.add_argument('--check', action='store_true', help='only check that the list fits the code')
    ap.add_argument('--list', action='store_true', help='print the ids and their tests')
    ap.add_argument('--tests', nargs='+', metavar='TEST',
                    help='run these tests instead of each entry\'s (does a new test kill it?)')
    ap.add_argument('--no-baseline', action='store_true', help='skip the unmutated run')
    ap.add_argument('--keep', action='store_true', help='keep the scratch copy (its path is printed)')
    ap.add_argument('--timeout', type=float, default=600.0, help='s per test run (default 600)')
    ap.add_argument('--out', help='directory of MUTANTS.md and mutants.json (default tests/, '
                    'none with --only)')
    opts = ap.parse_args(argv)
    try:
        entries = load()
        if opts.only:
            unknown = set(opts.only) - {e['id'] for e in entries}
            if unknown:
                raise ListError(f'unknown ids: {sorted(unknown)}')
            entries = [e for e in entries if e['id'] in opts.only]
        if opts.tests:
            entries = [dict(e, tests=list(opts.tests)) for e in entries]
        check(entries, installed=not (opts.check or opts.list))
    except ListError as exc:
        print(f'mutants: the list does not fit the code:\n{exc}', file=sys.stderr)
        return 2
    if opts.list:
        for e in entries:
            print(f"{e['id']:32} {' '.join(e['tests'])}")
        return 0
    if opts.check:
        print(f'mutants: {len(entries)} mutations fit the code')
        return 0

    t_start = time.monotonic()
    load_start = ' '.join(f'{v:.2f}' for v in os.getloadavg())
    scratch = Path(tempfile.mkdtemp(prefix='vsd-mutants-'))
    try:
        make_scratch(scratch)
        print(f'mutants: scratch copy {scratch}; {len(entries)} mutants')
        union = sorted({t for e in entries for t in e['tests']})
        baseline_s = 0.0
        if not opts.no_baseline:
            outcome, baseline_s, detail = run_tests(scratch, union, opts.timeout * 2)
            print(f'mutants: baseline ({len(union)} test selections) {outcome} in {baseline_s:.0f} s')
            if outcome != 'passed':
                print(f'mutants: the tests fail without any mutation ({detail}): fix that first',
                      file=sys.stderr)
                return 1
        results = []
        for k, e in enumerate(entries, 1):
            with Mutant(scratch, e):
                outcome, seconds, detail = run_tests(scratch, e['tests'], opts.timeout)
            if outcome == 'passed':
                verdict = 'survived (harmless)' if e.get('harmless') else 'SURVIVED'
            else:
                verdict = 'killed'
                detail = detail if outcome == 'failed' else f'{outcome}: {detail}'
            results.append(dict(id=e['id'], what=e['what'], file=e['file'], tests=e['tests'],
                                outcome=verdict, detail=detail, seconds=round(seconds, 1),
                                harmless=e.get('harmless')))
            print(f"[{k:2}/{len(entries)}] {verdict:19} {e['id']:32} {seconds:5.1f} s  {detail}",
                  flush=True)
    finally:
        if opts.keep:
            print(f'mutants: kept {scratch}')
        else:
            shutil.rmtree(scratch, ignore_errors=True)
    seconds = time.monotonic() - t_start
    killed = sum(r['outcome'] == 'killed' for r in results)
    survivors = [r for r in results if r['outcome'] != 'killed']
    dirty = [line for line in git('status', '--porcelain').splitlines()
             if not line.endswith(('tests/MUTANTS.md', 'tests/mutants.json'))]   # this run's output
    commit = git('rev-parse', '--short', 'HEAD') + (' + uncommitted changes' if dirty else '')
    meta = dict(date=datetime.date.today().isoformat(), commit=commit,
                machine=f'{os.cpu_count()} cores, Python {platform.python_version()}',
                seconds=seconds, baseline_seconds=baseline_s, load_start=load_start,
                load_end=' '.join(f'{v:.2f}' for v in os.getloadavg()),
                score=f'{killed}/{len(results)}')
    print(f'\nmutants: {killed} of {len(results)} killed in {seconds:.0f} s')
    for r in survivors:
        print(f"  survivor {r['id']}: {r['what']} -- {r.get('harmless') or 'NOT EXPLAINED'}")
    out = Path(opts.out) if opts.out else (None if opts.only or opts.tests else ROOT / 'tests')
    if out:
        out.mkdir(parents=True, exist_ok=True)
        (out / 'mutants.json').write_text(json.dumps(dict(meta, results=results), indent=2) + '\n')
        (out / 'MUTANTS.md').write_text(report_md(results, meta))
        print(f"mutants: wrote {out / 'MUTANTS.md'} and {out / 'mutants.json'}")
    return 1 if any(r['outcome'] == 'SURVIVED' for r in results) else 0


if __name__ == '__main__':
    sys.exit(main())
