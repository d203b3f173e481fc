"""Studies that run: known answers on a local Ray, serial = Ray, resume, failures recorded,
Ctrl-C keeps the finished trials, an unreachable --address is a clear error."""
import math
import os
import signal
import subprocess
import sys
import time

import pytest
import yaml

from vsd_study import cli, execute, spec, table, trial
from harness import scaled

# 12 short trials: each channel's damping ratio almost zero or well damped, C0 small (so the
# law's damping is what damps), from three start configurations along the self-motion.
KNOWN = {
    'name': 'known', 'arm': 'paper', 'scenarios': ['fig2'], 'duration': 1.5,
    'gains': {'c0': 0.05},
    'parameters': {'zeta_p': {'values': [0.03, 1.5]}, 'zeta_o': {'values': [0.03, 1.5]},
                   'self_motion_deg': {'values': [-40.0, 0.0, 60.0]}},
    'sampler': {'kind': 'grid'},
}
# Failures: an arm without rotor inertia and without torque limits (DESIGN §1: the loop then
# diverges within a few steps), and a start configuration the joint ranges forbid.
FAILING = {
    'name': 'failing', 'scenarios': ['fig2'], 'duration': 0.5,
    'options': {'saturate': False},
    'parameters': {'kp': {'values': [100.0, 1e5]}, 'self_motion_deg': {'values': [0.0, -120.0]}},
    'sampler': {'kind': 'grid'},
}


def _bare_arm(tmp_path):
    import re
    from vsd_core import arm
    text = arm.default_description_path().read_text()
    text = re.sub(r'armature: [0-9.]+', 'armature: 0.0', text)
    text = re.sub(r'effort_limit: [0-9.]+', 'effort_limit: 1.0e+6', text)
    path = tmp_path / 'bare_arm.yaml'
    path.write_text(text)
    return str(path)


def _study(tmp_path, doc, name=None):
    p = tmp_path / f'{name or doc["name"]}.yaml'
    p.write_text(yaml.safe_dump(doc, sort_keys=False))
    return spec.load_study(p)


def _numbers(rows):
    """Rows without the wall-clock and node columns, keyed by trial key."""
    return {r['key']: {k: v for k, v in r.items() if k not in ('wall_s', 'node')} for r in rows}


@pytest.fixture(scope='module')
def ray_local():
    """One local Ray (2 CPUs) for the module: start-up is paid once."""
    import ray
    os.environ.setdefault('RAY_USAGE_STATS_ENABLED', '0')
    ray.init(address='local', num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


def test_known_answers_on_ray_equal_the_serial_run(tmp_path, ray_local):
    study = _study(tmp_path, KNOWN)
    ex = execute.RayExecutor()
    assert not ex.owned and ex.workers == 2
    summary = execute.run_study(study, tmp_path / 'ray.csv', ex, progress=False)
    assert summary == {**summary, 'total': 12, 'run': 12, 'failed': 0, 'resumed': 0}
    _, rows = table.read(tmp_path / 'ray.csv')
    assert len(rows) == 12 and all(r['status'] == 'ok' for r in rows)
    by = {(r['p_zeta_p'], r['p_zeta_o'], r['p_self_motion_deg']): r for r in rows}
    for (zp, zo, sm), r in by.items():
        # Almost no damping in a channel: it overshoots there, by far more than 1 % of the step.
        if zp < 0.1:
            assert r['overshoot_position_pct'] > 10.0, r
        if zo < 0.1:
            assert r['overshoot_orientation_pct'] > 10.0, r
        # Damped, it overshoots at least 10x less (the other channel's swing can still push it
        # a little: measured up to ~4 %), and with both damped by less than 3 % / 1 %.
        for ch, i in (('position', 0), ('orientation', 1)):
            if (zp, zo)[i] > 1.0:
                low = by[(0.03, zo, sm)] if i == 0 else by[(zp, 0.03, sm)]
                assert r[f'overshoot_{ch}_pct'] < 0.1 * low[f'overshoot_{ch}_pct'], (r, low)
        if zp > 1.0 and zo > 1.0:
            assert r['overshoot_position_pct'] < 3.0 and r['overshoot_orientation_pct'] < 1.0, r
        # The normalisation holds: the law's damping ratio is the requested one.
        assert r['zeta_p'] == pytest.approx(zp) and r['zeta_o'] == pytest.approx(zo)
        assert r['self_motion_deg'] == pytest.approx(sm, abs=1e-6)
        assert r['energy_never_rises'] and r['peak_torque_ratio'] < 1.0
    # Each trial is a pure function of its inputs: the serial run gives the same numbers, bit
    # for bit, whatever worker and order Ray used.
    execute.run_study(study, tmp_path / 'serial.csv', execute.SerialExecutor(), progress=False)
    _, serial = table.read(tmp_path / 'serial.csv')
    assert _numbers(serial) == _numbers(rows)


def test_failures_are_recorded_with_their_reason_and_the_study_goes_on(tmp_path, ray_local):
    study = _study(tmp_path, {**FAILING, 'arm': _bare_arm(tmp_path)})
    summary = execute.run_study(study, tmp_path / 'r.csv', execute.RayExecutor(), progress=False)
    assert summary['run'] == 4 and summary['failed'] == 4
    _, rows = table.read(tmp_path / 'r.csv')
    by = {(r['p_kp'], r['p_self_motion_deg']): r for r in rows}
    for kp in (100.0, 1e5):
        diverged = by[(kp, 0.0)]
        assert diverged['status'] == 'failed' and diverged['reason'].startswith('diverged: '), diverged
        assert 'unstable' in diverged['reason'] or 'runaway' in diverged['reason'], diverged['reason']
        assert diverged['overshoot_position_pct'] is None       # no metrics of a diverged run
        r = by[(kp, -120.0)]
        assert r['status'] == 'failed' and 'outside the joint ranges' in r['reason'], r['reason']
    # A failed trial is a result too: a rerun does not repeat it.
    again = execute.run_study(study, tmp_path / 'r.csv', execute.SerialExecutor(), progress=False)
    assert again['run'] == 0 and again['resumed'] == 4


def test_resume_skips_finished_trials_and_drops_a_torn_line(tmp_path):
    study = _study(tmp_path, {**KNOWN, 'parameters': {'zeta_o': {'values': [0.3, 0.6, 1.2]}},
                              'duration': 0.3})
    out = tmp_path / 'results.csv'
    cols = trial.columns(study)
    first = trial.run_trial(study, study.scenarios[0], study.points()[0], 0)
    with table.Table(out, cols) as t:
        t.append(first)
    with open(out, 'a') as f:
        f.write('deadbeef,1,fig2,ok,')          # a kill in the middle of a row
    summary = execute.run_study(study, out, execute.SerialExecutor(), progress=False)
    assert summary['resumed'] == 1 and summary['run'] == 2
    header, rows = table.read(out)
    assert header == cols and len(rows) == 3 and len({r['key'] for r in rows}) == 3
    assert 'deadbeef' not in out.read_text()


def test_a_table_of_another_study_is_refused(tmp_path):
    a = _study(tmp_path, {**KNOWN, 'duration': 0.3, 'parameters': {'zeta_o': {'values': [0.5]}}})
    b = _study(tmp_path, {**KNOWN, 'name': 'other', 'duration': 0.3, 'parameters': {'zeta_p': {'values': [0.5]}}})
    execute.run_study(a, tmp_path / 'x.csv', progress=False)
    with pytest.raises(table.TableError, match='different study'):
        execute.run_study(b, tmp_path / 'x.csv', progress=False)


def test_unreachable_address_and_invalid_file_are_clear_errors(tmp_path, capsys):
    good = tmp_path / 'good.yaml'
    good.write_text(yaml.safe_dump({**KNOWN, 'duration': 0.3}, sort_keys=False))
    t0 = time.monotonic()
    assert cli.main(['run', str(good), '--address', '127.0.0.1:1', '-o', str(tmp_path / 'o')]) == 2
    err = capsys.readouterr().err
    assert 'study: error: --address 127.0.0.1:1: cannot reach a Ray head' in err, err
    assert time.monotonic() - t0 < scaled(30.0)
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml.safe_dump({**KNOWN, 'parameters': {'zeta_o': {'range': [1.0, 0.5]}}}))
    assert cli.main(['run', str(bad), '-o', str(tmp_path / 'b')]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'parameters.zeta_o.range: needs lo < hi' in err, err
    assert not (tmp_path / 'b').exists()          # nothing started


def test_ctrl_c_keeps_finished_trials_and_the_rerun_completes(tmp_path):
    """The CLI on its own local Ray, interrupted by SIGINT once some trials are in the table:
    exit 130 with every finished trial kept; the same command then runs only the rest, and the
    result equals an uninterrupted serial run."""
    doc = {**KNOWN, 'duration': 1.0,
           'parameters': {'zeta_o': {'range': [0.05, 1.5], 'scale': 'log'}, 'self_motion_deg': {'range': [0.0, 30.0]}},
           'sampler': {'kind': 'lhs', 'trials': 40, 'seed': 1}}
    path = tmp_path / 'study.yaml'
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    out = tmp_path / 'out'
    csv = out / 'results.csv'
    cmd = [sys.executable, '-m', 'vsd_study.cli', 'run', str(path), '-o', str(out), '--workers', '2',
           '--no-analysis', '--quiet']
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                         start_new_session=True)
    try:
        deadline = time.monotonic() + scaled(180.0)
        while time.monotonic() < deadline and p.poll() is None:
            if csv.exists() and csv.read_text().count('\n') >= 1 + 5:
                break
            time.sleep(0.2)
        assert p.poll() is None, p.communicate()[0]
        os.killpg(p.pid, signal.SIGINT)           # Ctrl-C in a terminal: the whole group
        output = p.communicate(timeout=scaled(60))[0]
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
    assert p.returncode == 130, output
    assert 'interrupted:' in output and 'Traceback' not in output, output
    assert 'Token authentication' not in output, output     # Ray's notice, not for a private instance
    header, kept = table.read(csv)
    assert 5 <= len(kept) < 40 and all(r['status'] == 'ok' for r in kept), output
    assert csv.read_text().endswith('\n')
    study = spec.load_study(path)
    summary = execute.run_study(study, csv, execute.SerialExecutor(), progress=False)
    assert summary['resumed'] == len(kept) and summary['run'] == 40 - len(kept)
    _, rows = table.read(csv)
    assert len(rows) == 40
    execute.run_study(study, tmp_path / 'serial.csv', execute.SerialExecutor(), progress=False)
    _, serial = table.read(tmp_path / 'serial.csv')
    assert _numbers(rows) == _numbers(serial)
    assert not any(math.isnan(r['overshoot_orientation_pct']) for r in rows)


def test_optuna_search_is_deterministic_and_resumes(tmp_path):
    """Optuna asks in batches and is told in trial order: two runs ask the same points; a rerun
    asks nothing new; the constraints reach Optuna (the best trial is feasible)."""
    doc = {**KNOWN, 'duration': 0.6, 'gains': {},
           'parameters': {'zeta_p': {'range': [0.05, 2.0], 'scale': 'log'},
                          'omega_p': {'range': [5.0, 30.0], 'scale': 'log'}},
           'sampler': {'kind': 'optuna', 'trials': 6, 'batch': 3, 'seed': 5},
           'objective': {'minimize': 'final_position_m', 'constraints': ['overshoot_position_pct <= 5']}}
    study = _study(tmp_path, doc)
    a = execute.run_study(study, tmp_path / 'a.csv', progress=False)
    execute.run_study(study, tmp_path / 'b.csv', progress=False)
    _, rows_a = table.read(tmp_path / 'a.csv')
    _, rows_b = table.read(tmp_path / 'b.csv')
    assert len(rows_a) == 6 and _numbers(rows_a) == _numbers(rows_b)
    assert sorted(r['trial'] for r in rows_a) == list(range(6))
    again = execute.run_study(study, tmp_path / 'a.csv', progress=False)
    assert again['run'] == 0 and again['resumed'] == 6
    best = next(r for r in rows_a if r['trial'] == a['best']['trial'])
    feasible = [r for r in rows_a if r['overshoot_position_pct'] <= 5]
    if feasible:
        assert best['overshoot_position_pct'] <= 5
        assert best['final_position_m'] == min(r['final_position_m'] for r in feasible)
