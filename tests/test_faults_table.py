"""docs/FAULTS.md is the fault suite's table: one row per test id of tests/test_faults_*.py, no
row without a test and no test without a row, and the file is what scripts/faults_md.py writes."""
import glob
import os
import re
import subprocess
import sys
from harness import scaled

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FAULTS_MD = os.path.join(REPO, 'docs', 'FAULTS.md')
# The fault suite: every tests/test_faults_*.py but this check of its table.
SUITE = sorted(os.path.relpath(f, REPO) for f in glob.glob(os.path.join(REPO, 'tests', 'test_faults_*.py'))
               if os.path.basename(f) != os.path.basename(__file__))
ROW_ID = re.compile(r'^\|.*\| `(test_faults_\w+\.py::[^`]+)` \|$')


def _run(*args, timeout=60):
    return subprocess.run([sys.executable, *args], cwd=REPO, capture_output=True, text=True,
                          timeout=scaled(timeout), env=os.environ.copy())


def table_ids():
    """The test id of every row of docs/FAULTS.md, in order (`test_faults_x.py::name[param]`)."""
    ids = []
    with open(FAULTS_MD) as f:
        for line in f:
            if line.startswith('| ') and not line.startswith(('| case |', '| --- |')):
                m = ROW_ID.match(line.rstrip('\n'))
                assert m, f'a FAULTS.md row without a test id: {line!r}'
                ids.append(m[1])
    return ids


def collected_ids():
    """The test ids pytest collects from the fault suite (path without `tests/`)."""
    r = _run('-m', 'pytest', '--collect-only', '-q', '-p', 'no:cacheprovider', *SUITE)
    assert r.returncode == 0, r.stdout + r.stderr
    ids = []
    for line in r.stdout.splitlines():
        m = re.fullmatch(r'tests/(test_faults_\w+\.py::\S+)', line.strip())
        if m:
            ids.append(m[1])
    assert ids, r.stdout
    return ids


def test_every_fault_test_has_one_row_and_every_row_a_test():
    assert len(SUITE) >= 6, SUITE
    rows, tests = table_ids(), collected_ids()
    assert len(rows) == len(set(rows)), sorted({i for i in rows if rows.count(i) > 1})   # one row each
    assert sorted(set(tests) - set(rows)) == [], 'tests without a row in docs/FAULTS.md'
    assert sorted(set(rows) - set(tests)) == [], 'rows of docs/FAULTS.md without a test'
    count = re.search(r'^(\d+) cases, ', open(FAULTS_MD).read(), re.M)
    assert count and int(count[1]) == len(rows) == len(tests)


def test_faults_md_is_what_the_generator_writes():
    r = _run(os.path.join('scripts', 'faults_md.py'), '--check')
    assert r.returncode == 0, r.stdout + r.stderr
    assert 'up to date' in r.stdout, r.stdout
