"""Fault suite, gain studies: a bad `arm:` or `--trials` is one line `study: error: <file>:
<field>: <problem>` and exit 2 before anything runs (no output directory, no Ray). The cluster's
faults (a node that cannot import the trials, a driver without the token) are in
tests/test_study_cluster.py (they need a real two-node cluster). Rows of docs/FAULTS.md."""
import pytest
import yaml

from vsd_study import cli

BASE = {'name': 'f', 'arm': 'paper', 'scenarios': ['fig2'], 'duration': 0.5,
        'parameters': {'zeta_p': {'range': [0.5, 1.5]}}, 'sampler': {'kind': 'lhs', 'trials': 4, 'seed': 1}}
GRID = {**BASE, 'parameters': {'zeta_p': {'values': [0.5, 1.5]}}, 'sampler': {'kind': 'grid'}}
CASES = {
    # id: (study file changes, extra CLI arguments, text the one error line contains)
    'unknown-arm': ({'arm': 'ur5'}, [], "arm: 'ur5': not paper, a shipped arm (gen3, iiwa14, panda)"),
    'arm-mapping-unknown-key': ({'arm': {'arm': 'panda', 'tool': 'gripper'}}, [], "arm: must be paper, a shipped arm's name"),
    'arm-urdf-missing': ({'arm': {'robot_description_file': 'nope.urdf'}}, [], 'arm: robot_description_file: no file'),
    'arm-bad-armature': ({'arm': {'arm': 'panda', 'joint_armature': -0.1}}, [], "arm: {'arm': 'panda', 'joint_armature': -0.1}: "),
    'trials-zero': ({}, ['--trials', '0'], '--trials must be an integer from 1'),
    'trials-on-a-grid': (GRID, ['--trials', '3'], 'a grid study has no number of trials'),
}


@pytest.mark.parametrize('case', sorted(CASES))
def test_bad_study_input_is_one_line_and_exit_2(tmp_path, capsys, case):
    changes, args, text = CASES[case]
    path = tmp_path / 'study.yaml'
    path.write_text(yaml.safe_dump({**BASE, **changes}, sort_keys=False))
    out = tmp_path / 'out'
    assert cli.main(['run', str(path), '-o', str(out), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith('study: error: ') and err.count('\n') == 1 and text in err, err
    assert not out.exists()                      # nothing started
