"""The analysis on synthetic tables with known answers: regions, threshold rules, Pareto front,
picks, and the answer's files."""
import math

import numpy as np
import pytest

from vsd_study import analysis, table


def test_regions_thresholds_and_pareto_front():
    assert list(analysis.region_labels([0.5, 3.0, 3.0, 0.0], [2.0, 0.0, 5.0, 0.9], 1.0)) == [
        'orientation_only', 'position_only', 'both', 'neither']
    x = np.array([0.1, 0.2, 0.3, 0.4, 1.2, 1.5, 2.0])
    acc, a, side = analysis.best_threshold(x, x < 1.0)
    assert acc == 1.0 and side == '<' and 0.4 < a < 1.2
    acc, a, side = analysis.best_threshold(x, x > 1.3)
    assert acc == 1.0 and side == '>' and 1.2 < a < 1.5
    ts = np.array([1.0, 2.0, 0.5, 3.0, 2.5, math.inf])
    ov = np.array([5.0, 1.0, 9.0, 0.0, 2.0, 0.0])
    assert analysis.pareto_front(ts, ov) == [2, 0, 1, 3]   # 4 is beaten by 1; 5 never settled


def _row(i, zp, zo, ratio, **extra):
    # A channel overshoots by (1 - zeta) * 20 % below zeta = 1: a known, linear-looking answer.
    row = {c: None for c in ('key', 'trial', 'scenario', 'status', 'reason')}
    row.update(key=f'k{i}', trial=float(i), scenario='s', status='ok', reason='', p_zeta_p=zp, p_zeta_o=zo,
               zeta_p_total=zp, zeta_o_total=zo, zeta_p=zp, zeta_o=zo, ratio=ratio, kp=400.0,
               cp=40.0, ko=40.0, co=4.0, c0=0.5, omega_p=10.0, omega_o=10.0 / ratio,
               self_motion_deg=0.0, overshoot_position_pct=max(0.0, (1.0 - zp) * 20.0),
               overshoot_orientation_pct=max(0.0, (1.0 - zo) * 20.0), ts_both_s=1.0 + zp + zo,
               ts_position_s=1.0, ts_orientation_s=1.0, final_position_m=1e-5,
               final_orientation_deg=1e-3, peak_torque_ratio=0.5, energy_never_rises=True,
               **{f'q0_{j}': 0.1 * j for j in range(1, 8)})
    row.update(extra)
    return row


def test_analysis_finds_the_coordinates_and_writes_the_answer(tmp_path):
    rng = np.random.default_rng(0)
    rows = [_row(i, *rng.uniform(0.2, 2.0, 2), rng.uniform(0.2, 5.0)) for i in range(300)]
    rows.append(_row(300, 0.5, 0.5, 1.0, peak_torque_ratio=2.0))      # saturated: left out
    rows.append({**_row(301, 0.5, 0.5, 1.0), 'status': 'failed', 'reason': 'diverged: x'})
    cols = list(rows[0])
    with table.Table(tmp_path / 'results.csv', cols) as t:
        for r in rows:
            t.append(r)
    report = analysis.write_analysis(tmp_path / 'results.csv', tmp_path)
    s = analysis.analyze(analysis.Results(tmp_path / 'results.csv'), 1.0)
    assert s['failed'] == 1 and s['failure_reasons'] == {'diverged': 1} and s['saturated'] == 1
    assert s['map_axes'] == ['zeta_p_total', 'zeta_o_total']
    rr = s['region_rule']
    assert rr['position']['accuracy'] == 1.0 and 0.9 < rr['position']['threshold'] < 1.0
    assert rr['orientation']['accuracy'] == 1.0 and rr['accuracy'] == 1.0
    assert s['picks']['orientation_only']['zeta_o_total'] < 0.95 < s['picks']['orientation_only']['zeta_p_total']
    assert s['picks']['position_only']['zeta_p_total'] < 0.95 < s['picks']['position_only']['zeta_o_total']
    rec = s['recommended']
    assert rec['overshoot_position_pct'] <= 1.0 and rec['overshoot_orientation_pct'] <= 1.0
    text = report.read_text()
    assert 'zeta_p_total < 0.9' in text and '![regions.png](regions.png)' in text
    for f in ('maps.png', 'regions.png', 'pareto.png', 'analysis.json'):
        assert (tmp_path / f).stat().st_size > 1000


def test_answer_is_titled_by_the_study_and_says_how_sure_its_rules_are(tmp_path):
    """answer.md: the study's name as title (not the output folder), each accuracy with its 95 %
    (Wilson) interval, and a caveat when few trials fitted the thresholds."""
    assert analysis.wilson_interval(6, 6) == pytest.approx((0.6097, 1.0), abs=1e-4)
    assert analysis.wilson_interval(50, 100) == pytest.approx((0.4038, 0.5962), abs=1e-4)
    rng = np.random.default_rng(1)
    rows = [_row(i, *rng.uniform(0.2, 2.0, 2), rng.uniform(0.2, 5.0)) for i in range(12)]
    with table.Table(tmp_path / 'out_dir' / 'results.csv', list(rows[0])) as t:
        for r in rows:
            t.append(r)
    study = tmp_path / 'tiny.yaml'
    study.write_text('name: tiny_study\nanalysis: {threshold_pct: 1.0}\n')
    text = analysis.write_analysis(tmp_path / 'out_dir' / 'results.csv', tmp_path / 'out_dir', study,
                                   make_figures=False).read_text()
    assert text.startswith('# Gain study: tiny_study\n'), text[:80]
    assert '100.0 % right (95 % interval 76-100 %)' in text, text
    assert '**Few trials (12):**' in text
