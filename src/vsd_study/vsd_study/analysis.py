"""Analysis of a study's results table: regions of the overshoot claim, maps, Pareto front,
the coordinates that state the regions most simply, a recommended gain set, ``answer.md``.

Regions (threshold ``tau`` % of the step, default 1 %): a trial overshoots in a channel when
that channel's overshoot exceeds ``tau``; **orientation only**, **position only**, **both**,
**neither**. Only finished (status ok), unsaturated (peak commanded torque within the limits)
trials define the regions: a saturated trial is no longer the linear spring-damper the claim is
about (how many saturated is reported).

Coordinates: for each candidate column (damping ratios with and without C0's share, natural
frequencies, their ratio, C0, the start's self-motion angle, the raw gains) the best one-sided
threshold rule ``column < a`` for "overshoots in position" and for "overshoots in orientation"
is found, with its accuracy over the trials. The pair with the highest accuracies is the one
the regions are simplest to state in: the maps use it, and the rule is written out.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from vsd_study import table as table_mod

CANDIDATES = ('zeta_p_total', 'zeta_o_total', 'zeta_p', 'zeta_o', 'ratio', 'omega_p', 'omega_o',
              'c0', 'self_motion_deg', 'kp', 'cp', 'ko', 'co')
REGIONS = ('orientation_only', 'position_only', 'both', 'neither')
REGION_TEXT = {'orientation_only': 'overshoot in orientation only',
               'position_only': 'overshoot in position only',
               'both': 'overshoot in both', 'neither': 'no overshoot'}
LOG_COLUMNS = {'zeta_p_total', 'zeta_o_total', 'zeta_p', 'zeta_o', 'ratio', 'omega_p', 'omega_o',
               'c0', 'kp', 'cp', 'ko', 'co'}


class Results:
    """The rows of a results table as arrays (``col(name)``: float array, NaN where empty)."""

    def __init__(self, csv):
        self.path = Path(csv)
        self.columns, self.rows = table_mod.read(self.path)
        self.rows.sort(key=lambda r: (r.get('trial') or 0))

    def col(self, name, rows=None):
        rows = self.rows if rows is None else rows
        out = np.full(len(rows), np.nan)
        for i, r in enumerate(rows):
            v = r.get(name)
            if isinstance(v, bool):
                out[i] = float(v)
            elif isinstance(v, float):
                out[i] = v
        return out

    def ok(self):
        return [r for r in self.rows if r['status'] == 'ok']


def region_labels(ov_p, ov_o, tau):
    """Region name per trial from the two overshoots (%) and the threshold ``tau`` (%)."""
    p, o = np.asarray(ov_p) > tau, np.asarray(ov_o) > tau
    out = np.where(p & o, 'both', np.where(p, 'position_only', np.where(o, 'orientation_only', 'neither')))
    return out


def best_threshold(x, y):
    """The rule ``x < a`` (or ``x > a``) that best predicts the boolean ``y``: ``(accuracy, a,
    side)``; ``a`` halfway between two neighbouring values of ``x``."""
    ok = np.isfinite(x)
    x, y = x[ok], y[ok].astype(bool)
    if len(x) == 0:
        return 0.0, math.nan, '<'
    order = np.argsort(x, kind='stable')
    xs, ys = x[order], y[order]
    n = len(xs)
    pos_below = np.concatenate(([0], np.cumsum(ys)))          # positives among the first k
    neg_above = (~ys).sum() - np.concatenate(([0], np.cumsum(~ys)))
    acc_lt = (pos_below + neg_above) / n                        # rule: y = (x < a), a after k
    acc_gt = 1.0 - acc_lt                                       # rule: y = (x > a)
    k_lt, k_gt = int(np.argmax(acc_lt)), int(np.argmax(acc_gt))

    def cut(k):
        if k == 0:
            return float(xs[0]) - 1e-12
        if k == n:
            return float(xs[-1]) + 1e-12
        return 0.5 * float(xs[k - 1] + xs[k])
    if acc_lt[k_lt] >= acc_gt[k_gt]:
        return float(acc_lt[k_lt]), cut(k_lt), '<'
    return float(acc_gt[k_gt]), cut(k_gt), '>'


def rule_accuracy(res, rule, channel, tau=1.0):
    """How often the threshold rule ``rule`` (``{column, side, threshold}``, e.g. another arm's
    ``region_rule['position']``) predicts "overshoots in ``channel``" over the unsaturated
    finished trials of ``res``: ``(accuracy, trials)``."""
    ok = res.ok()
    lin = [r for r, s in zip(ok, res.col('peak_torque_ratio', ok) > 1.0) if not s]
    y = res.col(f'overshoot_{channel}_pct', lin) > tau
    x = res.col(rule['column'], lin)
    pred = (x < rule['threshold']) if rule['side'] == '<' else (x > rule['threshold'])
    return (float((pred == y).mean()) if len(lin) else math.nan), len(lin)


def pareto_front(ts, ov):
    """Indices of the trials no other trial beats in both settling time and overshoot (both
    minimised), sorted by settling time."""
    idx = np.flatnonzero(np.isfinite(ts) & np.isfinite(ov))
    idx = idx[np.lexsort((ov[idx], ts[idx]))]
    front, best = [], math.inf
    for i in idx:
        if ov[i] < best:
            front.append(int(i))
            best = ov[i]
    return front


def analyze(res, tau=1.0):
    """Everything ``answer.md``, the figures and the demo's verdict use, as a JSON-ready dict."""
    rows_all = res.rows
    ok = res.ok()
    failed = [r for r in rows_all if r['status'] != 'ok']
    reasons = {}
    for r in failed:
        key = r['reason'].split(':')[0]
        reasons[key] = reasons.get(key, 0) + 1
    sat = res.col('peak_torque_ratio', ok) > 1.0
    lin = [r for r, s in zip(ok, sat) if not s]
    ov_p, ov_o = res.col('overshoot_position_pct', lin), res.col('overshoot_orientation_pct', lin)
    labels = region_labels(ov_p, ov_o, tau)
    counts = {k: int((labels == k).sum()) for k in REGIONS}

    rules = {}
    for channel, y in (('position', ov_p > tau), ('orientation', ov_o > tau)):
        table = []
        for c in CANDIDATES:
            x = res.col(c, lin)
            if np.isfinite(x).sum() < 2 or np.nanstd(x) == 0:
                continue
            acc, a, side = best_threshold(x, y)
            table.append({'column': c, 'accuracy': acc, 'threshold': a, 'side': side})
        table.sort(key=lambda d: -d['accuracy'])
        rules[channel] = table
    x_col, y_col = rules['position'][0]['column'], rules['orientation'][0]['column']
    if x_col == y_col:                                  # one axis cannot show both: next best
        y_col = next(d['column'] for d in rules['orientation'] if d['column'] != x_col)
    rp = next(d for d in rules['position'] if d['column'] == x_col)
    ro = next(d for d in rules['orientation'] if d['column'] == y_col)

    def rule(d, y_true):
        x = res.col(d['column'], lin)
        return (x < d['threshold']) if d['side'] == '<' else (x > d['threshold'])
    pred_p, pred_o = rule(rp, ov_p > tau), rule(ro, ov_o > tau)
    pred = region_labels(pred_p.astype(float) * 2 * tau, pred_o.astype(float) * 2 * tau, tau)
    region_rule = {
        'position': rp, 'orientation': ro,
        'accuracy': float((pred == labels).mean()) if len(labels) else math.nan,
        'per_region': {k: {'trials': int((labels == k).sum()),
                           'predicted_right': float(((pred == k) & (labels == k)).sum() / max(1, (labels == k).sum()))}
                       for k in REGIONS},
    }

    # The paper's coordinate: the ratio of the channels' speeds, omega_p / omega_o.
    ratio = res.col('ratio', lin)
    by_ratio = []
    edges = [0.1, 0.5, 1.0, 2.0, 10.0]
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (ratio >= lo) & (ratio < hi)
        by_ratio.append({'ratio': [lo, hi], 'trials': int(m.sum()),
                         **{k: float((labels[m] == k).mean()) if m.any() else math.nan for k in REGIONS}})

    # Pareto front: settling time (both channels) against the larger overshoot.
    ts = res.col('ts_both_s', lin)
    ov = np.maximum(ov_p, ov_o)
    front = pareto_front(ts, ov)

    # Picks: the trial deepest inside each one-channel region (largest margin past tau on both
    # sides) among those that settle within the run with E never rising: the demo runs these
    # through the nodes.
    never = res.col('energy_never_rises', lin) > 0.5
    settled = np.isfinite(res.col('ts_both_s', lin))
    picks = {}
    for name, margin in (('orientation_only', np.minimum(ov_o - tau, tau - ov_p)),
                         ('position_only', np.minimum(ov_p - tau, tau - ov_o))):
        m = np.where((labels == name) & never & settled, margin, -np.inf)
        if np.isfinite(m).any() and m.max() > 0:
            i = int(np.argmax(m))
            picks[name] = _row_summary(lin[i])

    # Recommendation: the fastest trial with no overshoot above tau in either channel, within
    # the torque limits, E never rising and converged (< 1 mm, < 0.1 deg at the end).
    fin_p, fin_o = res.col('final_position_m', lin), res.col('final_orientation_deg', lin)
    good = (labels == 'neither') & never & (fin_p < 1e-3) & (fin_o < 0.1) & np.isfinite(ts)
    recommended = None
    if good.any():
        i = int(np.flatnonzero(good)[np.argmin(ts[good])])
        recommended = _row_summary(lin[i])
    return {
        'results': str(res.path), 'threshold_pct': tau,
        'trials': len(rows_all), 'ok': len(ok), 'failed': len(failed), 'failure_reasons': reasons,
        'saturated': int(sat.sum()), 'linear_trials': len(lin), 'regions': counts,
        'rules': rules, 'map_axes': [x_col, y_col], 'region_rule': region_rule,
        'by_ratio': by_ratio,
        'pareto': [_row_summary(lin[i], short=True) for i in front],
        'picks': picks, 'recommended': recommended,
    }


_SUMMARY = ('key', 'trial', 'scenario', 'kp', 'cp', 'ko', 'co', 'c0', 'omega_p', 'omega_o', 'ratio',
            'zeta_p', 'zeta_o', 'zeta_p_total', 'zeta_o_total', 'self_motion_deg',
            'overshoot_position_pct', 'overshoot_orientation_pct', 'ts_both_s', 'ts_position_s',
            'ts_orientation_s', 'final_position_m', 'final_orientation_deg', 'peak_torque_ratio')


def _row_summary(row, short=False):
    keys = _SUMMARY if not short else ('key', 'trial', 'ts_both_s', 'overshoot_position_pct',
                                       'overshoot_orientation_pct', 'zeta_p_total', 'zeta_o_total',
                                       'ratio', 'kp', 'cp', 'ko', 'co', 'c0', 'self_motion_deg')
    out = {k: row.get(k) for k in keys}
    if not short:
        out['q0'] = [row[c] for c in sorted((c for c in row if c.startswith('q0_')), key=lambda c: int(c[3:]))]
    return out


# ---- figures ---------------------------------------------------------------------------------
def _binned(x, y, v, xe, ye, stat=np.median):
    grid = np.full((len(ye) - 1, len(xe) - 1), np.nan)
    ix, iy = np.digitize(x, xe) - 1, np.digitize(y, ye) - 1
    for j in range(len(ye) - 1):
        for i in range(len(xe) - 1):
            m = (ix == i) & (iy == j) & np.isfinite(v)
            if m.sum() >= 2:
                grid[j, i] = stat(v[m])
    return grid


def _edges(x, n=12, log=True):
    x = x[np.isfinite(x)]
    if log:
        return np.geomspace(x.min() * 0.999, x.max() * 1.001, n + 1)
    return np.linspace(x.min() - 1e-9, x.max() + 1e-9, n + 1)


def figures(res, summary, out):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from matplotlib.colors import BoundaryNorm, ListedColormap
    out = Path(out)
    ok = res.ok()
    lin = [r for r in ok if not (r.get('peak_torque_ratio') or 0) > 1.0]
    tau = summary['threshold_pct']
    xa, ya = summary['map_axes']
    x, y = res.col(xa, lin), res.col(ya, lin)
    xe, ye = _edges(x, log=xa in LOG_COLUMNS), _edges(y, log=ya in LOG_COLUMNS)
    files = []
    if sum(c.startswith('p_') for c in res.columns) < 2:
        return files + _start_figure(res, ok, out, plt)   # one parameter: no maps to draw

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6), constrained_layout=True)
    for ax, (col, label) in zip(axes, (('overshoot_position_pct', 'position overshoot [% of the step]'),
                                       ('overshoot_orientation_pct', 'orientation overshoot [% of the step]'),
                                       ('ts_both_s', 'settling time, both channels [s]'))):
        v = res.col(col, lin)
        v = np.where(np.isfinite(v), v, np.nan)
        g = _binned(x, y, v, xe, ye)
        m = ax.pcolormesh(xe, ye, g, shading='flat', cmap='viridis')
        fig.colorbar(m, ax=ax, label=f'median {label}')
        ax.set_xscale('log' if xa in LOG_COLUMNS else 'linear')
        ax.set_yscale('log' if ya in LOG_COLUMNS else 'linear')
        ax.set_xlabel(xa)
        ax.set_ylabel(ya)
        ax.set_title(label, fontsize=10)
        for d, axis in ((summary['region_rule']['position'], 'x'), (summary['region_rule']['orientation'], 'y')):
            (ax.axvline if axis == 'x' else ax.axhline)(d['threshold'], color='w', ls='--', lw=1)
    fig.suptitle(f'{res.path.parent.name}: medians per bin over {len(lin)} unsaturated trials; '
                 f'dashed: the thresholds of the region rule')
    fig.savefig(out / 'maps.png', dpi=90)
    plt.close(fig)
    files.append('maps.png')

    labels = region_labels(res.col('overshoot_position_pct', lin), res.col('overshoot_orientation_pct', lin), tau)
    code = {k: i for i, k in enumerate(REGIONS)}
    colors = ListedColormap(['tab:orange', 'tab:blue', 'tab:red', 'tab:green'])
    norm = BoundaryNorm(np.arange(-0.5, len(REGIONS)), len(REGIONS))
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8), constrained_layout=True)
    for ax, (cx, cy) in zip(axes, ((xa, ya), ('ratio', ya))):
        px, py = res.col(cx, lin), res.col(cy, lin)
        ax.scatter(px, py, c=[code[k] for k in labels], cmap=colors, norm=norm, s=9)
        ax.set_xscale('log' if cx in LOG_COLUMNS else 'linear')
        ax.set_yscale('log' if cy in LOG_COLUMNS else 'linear')
        ax.set_xlabel(cx + (' = omega_p / omega_o' if cx == 'ratio' else ''))
        ax.set_ylabel(cy)
        for name, pick in summary['picks'].items():
            ax.scatter([pick[cx]], [pick[cy]], marker='*', s=250, edgecolor='k',
                       color=colors(code[name]), zorder=5)
    handles = [plt.Line2D([], [], marker='o', ls='', color=colors(code[k]), label=REGION_TEXT[k]) for k in REGIONS]
    axes[1].legend(handles=handles, loc='best', fontsize=8)
    axes[0].set_title('regions (overshoot > %g %% of the step); stars: the demo\'s two runs' % tau, fontsize=10)
    axes[1].set_title('the same trials over the paper\'s coordinate, the gain ratio', fontsize=10)
    fig.savefig(out / 'regions.png', dpi=90)
    plt.close(fig)
    files.append('regions.png')

    ts = res.col('ts_both_s', lin)
    ov = np.maximum(res.col('overshoot_position_pct', lin), res.col('overshoot_orientation_pct', lin))
    front = pareto_front(ts, ov)
    fig, ax = plt.subplots(figsize=(7, 4.8), constrained_layout=True)
    fin = np.isfinite(ts)
    ax.scatter(ts[fin], np.maximum(ov[fin], 1e-3), s=6, color='0.6', label='trials (settled)')
    ax.plot(ts[front], np.maximum(ov[front], 1e-3), 'o-', color='tab:red', ms=4, label='Pareto front')
    rec = summary.get('recommended')
    if rec:
        ax.scatter([rec['ts_both_s']], [max(rec['overshoot_position_pct'], rec['overshoot_orientation_pct'], 1e-3)],
                   marker='*', s=250, color='gold', edgecolor='k', zorder=5, label='recommended')
    ax.set_yscale('log')
    ax.set_xlabel('settling time, both channels [s] (2 % band)')
    ax.set_ylabel('larger overshoot [% of the step] (floor 1e-3)')
    ax.axhline(tau, color='k', ls=':', lw=1)
    ax.legend(fontsize=8)
    fig.savefig(out / 'pareto.png', dpi=90)
    plt.close(fig)
    files.append('pareto.png')

    return files + _start_figure(res, ok, out, plt)


def _start_figure(res, ok, out, plt):
    """Overshoots against the start's self-motion angle, when the study varies it."""
    files = []
    sm = res.col('self_motion_deg', ok)
    if np.nanstd(sm) > 0:
        fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
        for col, label in (('overshoot_position_pct', 'position'), ('overshoot_orientation_pct', 'orientation')):
            v = res.col(col, ok)
            ax.scatter(sm, v, s=6, label=label)
        ax.set_xlabel('start configuration: self-motion angle [deg] (0 = the sim\'s IK solution)')
        ax.set_ylabel('overshoot [% of the step]')
        ax.legend(fontsize=8)
        fig.savefig(out / 'start.png', dpi=90)
        plt.close(fig)
        files.append('start.png')
    return files


# ---- text ------------------------------------------------------------------------------------
def _f(v, fmt='{:.3g}'):
    return '-' if v is None or (isinstance(v, float) and math.isnan(v)) else fmt.format(v)


def _rule_text(d):
    return f"{d['column']} {d['side']} {d['threshold']:.3g}"


def wilson_interval(k, n, z=1.96):
    """95 % (Wilson score) interval of a proportion ``k / n``: (lo, hi), both in [0, 1]."""
    if n <= 0:
        return (0.0, 1.0)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


FEW_TRIALS = 200       # below this many trials answer.md says how little its accuracies mean


def _right(acc, n):
    """``93.1 % right (95 % interval 90.2-95.2 %)``: an accuracy over ``n`` trials."""
    lo, hi = wilson_interval(round(acc * n), n)
    return f'{100 * acc:.1f} % right (95 % interval {100 * lo:.0f}-{100 * hi:.0f} %)'


def answer_markdown(s, figures_list):
    tau = s['threshold_pct']
    rr = s['region_rule']
    n_lin = s['linear_trials']
    lines = [f"# Gain study: {s.get('study') or Path(s['results']).parent.name}", '',
             f"{s['trials']} trials ({s['ok']} finished, {s['failed']} failed"
             + (f": {', '.join(f'{k} {v}' for k, v in s['failure_reasons'].items())}" if s['failed'] else '')
             + f"); {s['saturated']} saturated (commanded torque above a limit) are left out of the "
             f"regions, {s['linear_trials']} define them. An overshoot counts above {tau:g} % of the step.", '',
             '## Regions', '',
             '| region | trials | share |', '| --- | ---: | ---: |']
    n = max(1, s['linear_trials'])
    for k in REGIONS:
        lines.append(f"| {REGION_TEXT[k]} | {s['regions'][k]} | {100 * s['regions'][k] / n:.1f} % |")
    lines += ['', f"**Simplest statement** (threshold rules, accuracy over the trials): position overshoots "
              f"when `{_rule_text(rr['position'])}` ({_right(rr['position']['accuracy'], n_lin)}), orientation "
              f"overshoots when `{_rule_text(rr['orientation'])}` ({_right(rr['orientation']['accuracy'], n_lin)}); "
              f"together they give the region of {100 * rr['accuracy']:.1f} % of the trials."]
    if n_lin < FEW_TRIALS:
        lines += ['', f"**Few trials ({n_lin}):** each threshold is fitted to these same trials, so its accuracy "
                      "here is optimistic and the interval wide; run more trials before relying on a rule."]
    lines += ['',
              '| column | predicts position overshoot | predicts orientation overshoot |', '| --- | --- | --- |']
    by_col = {d['column']: d for d in s['rules']['orientation']}
    for d in s['rules']['position']:
        o = by_col.get(d['column'])
        lines.append(f"| {d['column']} | {_rule_text(d)}: {100 * d['accuracy']:.1f} % | "
                     f"{_rule_text(o) + ': ' + format(100 * o['accuracy'], '.1f') + ' %' if o else '-'} |")
    lines += ['', '**The paper\'s coordinate**, the ratio of the channels\' speeds omega_p / omega_o, share of '
              'the trials in each region:', '',
              '| omega_p / omega_o | trials | ' + ' | '.join(REGION_TEXT[k] for k in REGIONS) + ' |',
              '| --- | ---: |' + ' ---: |' * len(REGIONS)]
    for b in s['by_ratio']:
        lines.append(f"| {b['ratio'][0]:g} - {b['ratio'][1]:g} | {b['trials']} | "
                     + ' | '.join(_f(100 * b[k], '{:.0f} %') if b[k] == b[k] else '-' for k in REGIONS) + ' |')
    lines += ['', '## Picks (run through the nodes by the demo)', '',
              '| region | trial | kp | cp | ko | co | c0 | zeta_p_total | zeta_o_total | omega_p/omega_o '
              '| self-motion [deg] | overshoot pos / ori [%] | settling [s] |',
              '| --- |' + ' ---: |' * 12]
    for name, p in s['picks'].items():
        lines.append(f"| {REGION_TEXT[name]} | {int(p['trial'])} | {p['kp']:.4g} | {p['cp']:.4g} | {p['ko']:.4g} | "
                     f"{p['co']:.4g} | {p['c0']:.3g} | {p['zeta_p_total']:.3g} | {p['zeta_o_total']:.3g} | "
                     f"{p['ratio']:.3g} | {p['self_motion_deg']:.1f} | {p['overshoot_position_pct']:.2f} / "
                     f"{p['overshoot_orientation_pct']:.2f} | {_f(p['ts_both_s'], '{:.2f}')} |")
    rec = s.get('recommended')
    if rec:
        lines += ['', '## Recommended gains', '',
                  f"Fastest trial with no overshoot above {tau:g} % in either channel, within the torque "
                  f"limits, E never rising, converged: trial {int(rec['trial'])}, kp = {rec['kp']:.4g} N/m, "
                  f"cp = {rec['cp']:.4g} N s/m, ko = {rec['ko']:.4g} N m, co = {rec['co']:.4g} N m s, "
                  f"C0 = {rec['c0']:.3g} N m s (zeta_p_total {rec['zeta_p_total']:.2f}, zeta_o_total "
                  f"{rec['zeta_o_total']:.2f}, omega_p/omega_o {rec['ratio']:.2f}), settling {rec['ts_both_s']:.2f} s, "
                  f"overshoot {rec['overshoot_position_pct']:.2f} % / {rec['overshoot_orientation_pct']:.2f} %, "
                  f"from self-motion {rec['self_motion_deg']:.0f} deg."]
    lines += ['', '## Pareto front (settling time against the larger overshoot)', '',
              '| trial | settling [s] | overshoot pos / ori [%] | zeta_p_total | zeta_o_total | omega_p/omega_o | kp | cp | ko | co | c0 |',
              '| ---: |' + ' ---: |' * 10]
    for p in s['pareto'][:15]:
        lines.append(f"| {int(p['trial'])} | {p['ts_both_s']:.3f} | {p['overshoot_position_pct']:.2f} / "
                     f"{p['overshoot_orientation_pct']:.2f} | {p['zeta_p_total']:.2f} | {p['zeta_o_total']:.2f} | "
                     f"{p['ratio']:.2f} | {p['kp']:.4g} | {p['cp']:.4g} | {p['ko']:.4g} | {p['co']:.4g} | {p['c0']:.3g} |")
    lines += ['', '## Figures', ''] + [f'![{f}]({f})' for f in figures_list]
    return '\n'.join(lines) + '\n'


def write_analysis(csv, out, study_file=None, make_figures=True):
    """analysis.json, answer.md and the figures of a results table, into ``out``."""
    import yaml
    tau = 1.0
    if study_file is not None:
        doc = yaml.safe_load(Path(study_file).read_text()) or {}
        tau = float((doc.get('analysis') or {}).get('threshold_pct', tau))
    res = Results(csv)
    if not res.ok():
        raise table_mod.TableError(f'{csv}: no finished trial to analyze')
    summary = analyze(res, tau)
    if study_file is not None:
        summary['study'] = str(doc.get('name') or Path(study_file).stem)
    out = Path(out)
    files = figures(res, summary, out) if make_figures and summary['linear_trials'] > 3 else []
    (out / 'analysis.json').write_text(json.dumps(summary, indent=1, default=float, allow_nan=True))
    (out / 'answer.md').write_text(answer_markdown(summary, files))
    return out / 'answer.md'
