"""`make mutants` stays usable: every planted bug of tests/mutants.yaml still fits the code it
mutates (its text found exactly once, the mutant compiles, its tests exist), and the tool fails
loudly when one does not. The mutants themselves run only in `make mutants`."""
import importlib.util
import os
import subprocess
import sys

import pytest
from harness import scaled

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope='module')
def mutants():
    spec = importlib.util.spec_from_file_location('mutants', os.path.join(REPO, 'scripts', 'mutants.py'))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_mutation_fits_the_code(mutants):
    entries = mutants.load()
    assert len(entries) >= 25
    mutants.check(entries, installed=False)   # raises ListError naming each entry that does not fit
    files = {e['file'].split('/')[-1] for e in entries}
    for wanted in ('law.py', 'controller_node.py', 'goal_node.py', 'commands.py', 'quaternion.py',
                   'euler.py', 'metrics.py', 'writer.py', 'record.py', 'chunks.py', 'cdr.py'):
        assert wanted in files, f'no mutation in {wanted}'


def test_a_mutation_whose_text_moved_is_a_loud_error(mutants, tmp_path):
    entry = dict(id='moved', what='x', file='src/vsd_sim/vsd_sim/commands.py',
                 find='text that is not in the file', replace='y', tests=['tests/test_mutants.py'])
    with pytest.raises(mutants.ListError, match="moved: the text to mutate occurs 0 times"):
        mutants.check([entry], installed=False)
    twice = dict(entry, id='twice', find='tau')
    with pytest.raises(mutants.ListError, match='twice: the text to mutate occurs [0-9]+ times'):
        mutants.check([twice], installed=False)
    broken = dict(entry, id='broken', find='return clipped, bool((clipped != tau).any())',
                  replace='return clipped,, 1')
    with pytest.raises(mutants.ListError, match='broken: the mutant does not compile'):
        mutants.check([broken], installed=False)
    gone = dict(entry, id='gone', find='return clipped, bool((clipped != tau).any())',
                replace='return tau, True', tests=['tests/test_mutants.py::test_no_such_test'])
    with pytest.raises(mutants.ListError, match='gone: no test test_no_such_test'):
        mutants.check([gone], installed=False)


def test_the_command_line_check_passes_and_names_the_count():
    r = subprocess.run([sys.executable, os.path.join(REPO, 'scripts', 'mutants.py'), '--check'],
                       capture_output=True, text=True, timeout=scaled(60), cwd=REPO)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.startswith('mutants: ') and 'mutations fit the code' in r.stdout


def test_a_mutant_is_applied_to_both_copies_and_undone(mutants, tmp_path):
    """The scratch copy's src file and its installed copy get the bug, and get it back out."""
    rel = 'src/vsd_sim/vsd_sim/commands.py'
    original = open(os.path.join(REPO, rel)).read()
    for path in (tmp_path / rel, mutants.install_path(tmp_path, rel)):
        path.parent.mkdir(parents=True)
        path.write_text(original)
    entry = dict(id='m', what='x', file=rel, find='return clipped, bool((clipped != tau).any())',
                 replace='return tau, bool((clipped != tau).any())', tests=[])
    with mutants.Mutant(tmp_path, entry):
        for path in (tmp_path / rel, mutants.install_path(tmp_path, rel)):
            text = path.read_text()
            assert entry['replace'] in text and entry['find'] not in text
    for path in (tmp_path / rel, mutants.install_path(tmp_path, rel)):
        assert path.read_text() == original
