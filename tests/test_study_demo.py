"""The demo's overshoot verdict comes from the committed gain study: its two gain sets, run
through the real nodes in lockstep from the trials' own start joints, give the runner's numbers
for the same trials, and land in the regions the study measured."""
import math

import pytest

from vsd_bag import analyze
from vsd_bringup import runs as demo_runs
from vsd_study import spec, trial, verdict


@pytest.fixture(scope='module')
def result():
    return verdict.StudyResult()


def _same_numbers(fresh, committed, rel=1e-9, tiny=1e-12):
    """The columns whose values differ beyond `rel` or, for a value near 0 (a difference of
    large numbers, e.g. E's largest rise -1.8e-9 J), `tiny` (text and integers: at all)."""
    keys = (fresh.keys() | committed.keys()) - {'wall_s', 'node'}
    differ = {}
    for k in keys:
        a, b = fresh.get(k), committed.get(k)
        if isinstance(a, float) and isinstance(b, float):
            if not (a == b or math.isclose(a, b, rel_tol=rel, abs_tol=tiny)):
                differ[k] = (a, b)
        elif a != b:
            differ[k] = (a, b)
    return differ


def test_the_committed_table_is_current(result):
    """Rerunning a few committed trials now gives their committed numbers (so the table belongs
    to this code, arm and study file), and every trial key is the study's. The last bits move:
    the tables were written with the numpy law and trials now run the compiled one (sums in
    another order: ~1e-15 per step), and on another x86-64 (seen: the table from an Intel Xeon
    rerun on an AMD EPYC, start joints and gains 1 ulp apart: numpy's and OpenBLAS's kernels
    differ by instruction set), so floats agree to 1e-9 relative (1e-12 near 0), every text and
    count exactly. A changed formula, gain or study file moves them far more."""
    study = spec.load_study(result.dir / 'study.yaml')
    rows = result.results.rows
    expected = {spec.trial_key(study, study.scenarios[0], p) for p in study.points()}
    assert {r['key'] for r in rows} == expected
    for r in rows[:: max(1, len(rows) // 3)][:3]:
        point = {n: r[f'p_{n}'] for n in study.parameter_names}
        fresh = trial.run_trial(study, study.scenarios[0], point, int(r['trial']))
        assert not _same_numbers(fresh, r), (r['trial'], _same_numbers(fresh, r))


def test_study_runs_through_the_nodes_agree_with_the_runner(tmp_path, result):
    plan = demo_runs.load_plan()
    runs = [r for r in plan if r.get('study_pick')]
    assert sorted(r['study_pick'] for r in runs) == ['orientation_only', 'position_only']
    tau = result.summary['threshold_pct']
    analyzed = {}
    for r in runs:
        assert r['duration'] == result.duration
        assert r['overrides']['sim']['initial_state'] == 'joints'
        bag, _ = demo_runs.record_run(r, tmp_path, progress=False)
        run = analyze.Run(bag, label=r['name']).analyze()
        analyzed[r['name']] = run
        pairs, ok = verdict.agreement(r['study_trial'], run.segments[0])
        assert ok, (r['name'], pairs)
        over = run.segments[0]['overshoot']
        p, o = over['position']['percent'], over['orientation']['percent']
        if r['study_pick'] == 'orientation_only':
            assert o > tau >= p, (p, o)
        else:
            assert p > tau >= o, (p, o)
    c = verdict.claim(analyzed, plan, result)
    assert c['node_runs_agree'] and c['verdict'].startswith('reproduced only in a region'), c
    assert sum('agree' in n for n in c['numbers']) == 2


def test_the_report_has_a_study_row_per_shipped_arm(result):
    """Each shipped arm's committed study gives a row: its regions and, checked here by hand, the
    paper arm's damping-ratio rule applied to this arm's unsaturated trials."""
    import numpy as np
    from vsd_core import description
    rows = verdict.arm_study_rows(description.shipped_arms(), result)
    assert [r['arm'] for r in rows] == list(description.shipped_arms())
    paper = result.summary['region_rule']
    for r in rows:
        res = verdict.StudyResult(r['arm'])
        assert r['trials'] == res.summary['trials'] and r['trials'] >= 100
        # The table belongs to its study file as it is now (new arm-file gains keep its keys).
        from vsd_study import execute
        assert execute.remaining(spec.load_study(res.dir / 'study.yaml'), res.dir / 'results.csv') == 0
        ok = [t for t in res.results.ok() if not t['peak_torque_ratio'] > 1.0]
        for ch in ('position', 'orientation'):
            rule = paper[ch]
            x = np.array([t[rule['column']] for t in ok])
            pred = x < rule['threshold'] if rule['side'] == '<' else x > rule['threshold']
            truth = np.array([t[f'overshoot_{ch}_pct'] > result.summary['threshold_pct'] for t in ok])
            assert r['paper_rule'][ch]['accuracy_here'] == float((pred == truth).mean())
        assert abs(sum(r['shares'].values()) - 1.0) < 1e-12
    lines = verdict.arm_study_lines(description.shipped_arms())
    assert sum(line.startswith(f'| {a} |') for a in description.shipped_arms() for line in lines) == 3
