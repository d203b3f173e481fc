"""The set-up's bad-input answers: a missing tool stops it with one line saying what to install.

The checks run before .venv or ros2_ws are touched, so these runs change nothing."""
import os
import shutil
import subprocess

import pytest
from harness import scaled

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TOOLS = ['bash', 'dirname', 'date', 'mkdir', 'flock', 'python3.11', 'cc', 'c++', 'cmake', 'make',
         'sha256sum', 'cut', 'cat', 'find', 'grep', 'sed', 'awk', 'tail', 'chmod']


def _run(tmp_path, missing=(), env=None):
    bin_dir = tmp_path / 'bin'
    bin_dir.mkdir()
    for tool in TOOLS:
        path = shutil.which(tool)
        if tool not in missing and path:
            os.symlink(path, bin_dir / tool)
    e = {'PATH': str(bin_dir), 'HOME': str(tmp_path)}
    e.update(env or {})
    # A scratch copy of the script and its lock directory: the real workspace is never touched.
    root = tmp_path / 'repo'
    (root / 'scripts').mkdir(parents=True)
    shutil.copy(os.path.join(REPO, 'scripts', 'bootstrap.sh'), root / 'scripts')
    return subprocess.run([shutil.which('bash'), str(root / 'scripts' / 'bootstrap.sh')], env=e,
                          capture_output=True, text=True, timeout=scaled(60))


@pytest.mark.parametrize('missing, words', [
    (['cmake'], 'cmake not found: install cmake'),
    (['cc'], 'no C compiler (cc): install gcc'),
    (['c++'], 'no C++ compiler (c++): install g++'),
    (['python3.11'], 'Python 3.11 not found: install python3.11'),
])
def test_missing_tool_is_named_in_one_line(tmp_path, missing, words):
    r = _run(tmp_path, missing)
    assert r.returncode == 1
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and words in lines[0], r.stderr
    assert not (tmp_path / 'repo' / '.venv').exists()


def test_wrong_python_version_is_named(tmp_path):
    r = _run(tmp_path, env={'PYTHON': shutil.which('bash')})
    assert r.returncode == 1 and 'need Python 3.11' in r.stderr, r.stderr


def test_failed_wheel_install_names_the_package(tmp_path):
    """A requirement pip cannot get stops the set-up naming it (scratch venv, ~5 s)."""
    root = tmp_path / 'repo'
    (root / 'scripts').mkdir(parents=True)
    shutil.copy(os.path.join(REPO, 'scripts', 'bootstrap.sh'), root / 'scripts')
    (root / 'requirements.txt').write_text('vsd-no-such-wheel-anywhere==0.0.1\n')
    env = dict(os.environ, PIP_NO_INDEX='1', PIP_FIND_LINKS=str(tmp_path))
    r = subprocess.run(['bash', str(root / 'scripts' / 'bootstrap.sh')], env=env,
                       capture_output=True, text=True, timeout=scaled(300))
    assert r.returncode == 1
    assert 'failed to download or install vsd-no-such-wheel-anywhere==0.0.1' in r.stderr, r.stderr
