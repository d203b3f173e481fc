"""The demo's verdict on the paper's overshoot claim, from the committed gain study.

The study (``config/study_fig2.yaml``, run by ``make study``; its table is committed in
``docs/study/fig2/results.csv`` and installed to ``share/vsd_study/study/fig2``) measured where
"overshoot in orientation only" holds and where the opposite does. The demo does not rerun it:
it reads the table, states the regions, and runs one gain set from inside each region (the
trial deepest inside it) through the real nodes in lockstep, from the trial's own start joints,
for the study's duration -- so the node run must give the runner's numbers for that trial.

Runs in ``config/demo.yaml`` opt in with ``study_pick: orientation_only`` (or
``position_only``); :func:`expand_plan` fills their gains, start joints and duration.
"""
from __future__ import annotations

import math
from pathlib import Path

from vsd_study import analysis

STUDY = 'fig2'
CLAIM_MARK = 'an overshoot appears in orientation only'   # the demo's claim this verdict replaces
# A node run agrees with the runner's trial when every compared number is this close (measured:
# ~1e-14 relative; the runner's time is a float sum, the bag's stamps integer ns).
AGREE_REL, AGREE_ABS = 1e-9, 1e-9
COMPARED = (('overshoot_position_pct', ('overshoot', 'position', 'percent')),
            ('overshoot_orientation_pct', ('overshoot', 'orientation', 'percent')),
            ('ts_both_s', ('settling_time_s', 'both')),
            ('final_position_m', ('final_error', 'position_m')),
            ('final_orientation_deg', ('final_error', 'orientation_deg')))


def result_dir(name=STUDY):
    """``share/vsd_study/study/<name>`` of the installed workspace, else ``docs/study/<name>``
    of the source checkout."""
    try:
        from ament_index_python.packages import get_package_share_directory
        d = Path(get_package_share_directory('vsd_study')) / 'study' / name
        if (d / 'results.csv').is_file():
            return d
    except (ImportError, LookupError, OSError, ValueError):
        pass
    return Path(__file__).resolve().parents[3] / 'docs' / 'study' / name


class StudyResult:
    """The committed study: its file, its table and the analysis of it (regions, picks)."""

    def __init__(self, name=STUDY, directory=None):
        import yaml
        self.dir = Path(directory) if directory else result_dir(name)
        csv = self.dir / 'results.csv'
        if not csv.is_file():
            raise FileNotFoundError(f'no committed study result {csv} (run `make study`)')
        self.doc = yaml.safe_load((self.dir / 'study.yaml').read_text()) or {}
        self.duration = float(self.doc['duration'])
        tau = float((self.doc.get('analysis') or {}).get('threshold_pct', 1.0))
        self.results = analysis.Results(csv)
        self.summary = analysis.analyze(self.results, tau)

    def pick(self, region):
        return self.summary['picks'].get(region)


def node_overrides(pick):
    """Per-node parameter overrides that make the nodes run the trial ``pick``."""
    return {'controller': {'kp': float(pick['kp']), 'cp': float(pick['cp']), 'ko': float(pick['ko']),
                           'co': float(pick['co']), 'c0': [float(pick['c0'])] * 7},
            'sim': {'initial_state': 'joints', 'initial_joint_positions': [float(v) for v in pick['q0']]}}


def expand_plan(runs, result=None):
    """The demo's runs with every ``study_pick`` run's overrides and duration filled in from
    the committed study (overrides the run already has are kept on top)."""
    picked = [r for r in runs if r.get('study_pick')]
    if not picked:
        return runs
    result = result or StudyResult()
    for r in picked:
        pick = result.pick(r['study_pick'])
        if pick is None:
            raise ValueError(f"demo run {r['name']}: the study {result.dir} has no trial in the region "
                             f"{r['study_pick']!r}")
        over = node_overrides(pick)
        for node, values in (r.get('overrides') or {}).items():
            over.setdefault(node, {}).update(values)
        r['overrides'] = over
        r.setdefault('duration', result.duration)
        r['study_trial'] = pick
    return runs


def _get(seg, path):
    v = seg
    for k in path:
        v = None if v is None else v.get(k)
    return math.inf if v is None else float(v)


def agreement(pick, segment):
    """``{column: (runner, node)}`` and whether they agree, for one single-segment node run."""
    pairs = {col: (float(pick[col]) if pick[col] is not None else math.inf, _get(segment, path))
             for col, path in COMPARED}
    ok = all((a == b) or abs(a - b) <= AGREE_ABS + AGREE_REL * abs(a) for a, b in pairs.values())
    return pairs, ok


def claim(runs_by_name, plan, result=None):
    """The overshoot claim with the study's regions and the node runs of the two picks.

    ``runs_by_name``: analyzed demo runs (``vsd_bag.analyze.Run``); ``plan``: the expanded runs.
    """
    result = result or StudyResult()
    s = result.summary
    rr = s['region_rule']
    tau = s['threshold_pct']
    n = max(1, s['linear_trials'])
    rule = analysis._rule_text
    numbers = [
        f"gain study `{result.dir.name}`: {s['trials']} trials of the Fig. 2 move ({s['linear_trials']} "
        f"unsaturated) over omega_p, omega_o, zeta_p, zeta_o, C0 and the start's self-motion angle; "
        f"overshoot counted above {tau:g} % of the step",
        f"orientation only: {s['regions']['orientation_only']} trials ({100 * s['regions']['orientation_only'] / n:.0f} %), "
        f"position only: {s['regions']['position_only']} ({100 * s['regions']['position_only'] / n:.0f} %), "
        f"both: {s['regions']['both']}, neither: {s['regions']['neither']}",
        f"the regions in two coordinates: position overshoots when {rule(rr['position'])}, orientation when "
        f"{rule(rr['orientation'])} ({100 * rr['accuracy']:.0f} % of the trials classified right)",
        'share of orientation-only trials by omega_p / omega_o: ' + ', '.join(
            f"{b['ratio'][0]:g}-{b['ratio'][1]:g}: {100 * b['orientation_only']:.0f} %"
            for b in s['by_ratio'] if b['trials']),
    ]
    agree_all = True
    ran = 0
    for r in plan:
        pick = r.get('study_trial')
        if not pick or r['name'] not in runs_by_name:
            continue
        seg = runs_by_name[r['name']].segments[0]
        pairs, ok = agreement(pick, seg)
        agree_all &= ok
        ran += 1
        numbers.append(
            f"{r['name']} (study trial {int(pick['trial'])}: kp {pick['kp']:.4g}, cp {pick['cp']:.4g}, ko {pick['ko']:.4g}, "
            f"co {pick['co']:.4g}, C0 {pick['c0']:.3g}; zeta_p {pick['zeta_p_total']:.2f}, zeta_o {pick['zeta_o_total']:.2f}, "
            f"omega_p/omega_o {pick['ratio']:.2f}, self-motion {pick['self_motion_deg']:.0f} deg) through the nodes: "
            f"overshoot position {pairs['overshoot_position_pct'][1]:.2f} %, orientation "
            f"{pairs['overshoot_orientation_pct'][1]:.2f} %; runner {pairs['overshoot_position_pct'][0]:.2f} % / "
            f"{pairs['overshoot_orientation_pct'][0]:.2f} %: {'agree' if ok else 'DISAGREE'}")
    held = s['regions']['orientation_only'] > 0
    ratio_rows = [b for b in s['by_ratio'] if b['trials']]
    ratio_decides = bool(ratio_rows) and max(b['orientation_only'] for b in ratio_rows) > 0.5
    def negated(d):
        return f"{d['column']} {'>=' if d['side'] == '<' else '<='} {d['threshold']:.3g}"
    share = {k: 100 * s['regions'][k] / n for k in ('orientation_only', 'position_only')}
    verdict = (
        (f"reproduced only in a region: orientation only where {rule(rr['orientation'])} and "
         f"{negated(rr['position'])} ({share['orientation_only']:.0f} % of the trials); the opposite, "
         f"position only, where {rule(rr['position'])} and {negated(rr['orientation'])} "
         f"({share['position_only']:.0f} %). "
         + ('The gain ratio decides it.' if ratio_decides else
            'The position gain being prior (omega_p > omega_o) does not decide it: each channel overshoots '
            'when its own damping ratio is low.'))
        if held else 'not reproduced: no trial of the study overshoots in orientation only')
    if ran and not agree_all:
        verdict += ' (WARNING: a node run disagrees with the runner)'
    return {'claim': 'With the position gain prior to the orientation gain, an overshoot appears in '
                     'orientation only (Sec. 4.2, 1).',
            'numbers': numbers, 'verdict': verdict, 'study': str(result.dir), 'node_runs_agree': agree_all}


def amend_claims(claims, runs_by_name, plan):
    """``claims`` with the overshoot claim's verdict taken from the study (its old numbers kept)."""
    try:
        result = StudyResult()
    except FileNotFoundError as exc:
        return claims + [{'claim': 'Overshoot regions (gain study)', 'numbers': [str(exc)],
                          'verdict': 'not available'}]
    new = claim(runs_by_name, plan, result)
    out, replaced = [], False
    for c in claims:
        if CLAIM_MARK in c['claim'] and not replaced:
            new['numbers'] = c['numbers'] + new['numbers']
            out.append(new)
            replaced = True
        else:
            out.append(c)
    return out if replaced else out + [new]


# ---- the shipped arms' studies (config/study_<arm>.yaml, docs/study/<arm>/) --------------------
def arm_study_rows(arms, paper=None):
    """One row per arm with a committed study: its regions (shares of the unsaturated trials),
    its own best threshold rule per channel with its accuracy, and the paper arm's rule (of
    the fig2 study) applied to this arm's trials with its accuracy. Arms without a committed
    study are left out."""
    paper = paper or StudyResult()
    pr = paper.summary['region_rule']
    rows = []
    for arm in arms:
        try:
            res = StudyResult(arm)
        except FileNotFoundError:
            continue
        s = res.summary
        n = max(1, s['linear_trials'])
        rr = s['region_rule']
        paper_rule = {ch: analysis.rule_accuracy(res.results, pr[ch], ch, s['threshold_pct'])[0]
                      for ch in ('position', 'orientation')}
        rows.append({'arm': arm, 'trials': s['trials'], 'linear_trials': s['linear_trials'],
                     'shares': {k: s['regions'][k] / n for k in analysis.REGIONS},
                     'rule': {ch: {**rr[ch]} for ch in ('position', 'orientation')},
                     'paper_rule': {ch: {**pr[ch], 'accuracy_here': paper_rule[ch]} for ch in paper_rule},
                     'recommended': s.get('recommended'), 'dir': str(res.dir)})
    return rows


def arm_study_lines(arms):
    """The report's table of the shipped arms' studies (markdown lines; none without one)."""
    try:
        rows = arm_study_rows(arms)
    except FileNotFoundError:
        return []
    if not rows:
        return []
    rule = analysis._rule_text
    out = ['### Overshoot regions per arm (gain studies)', '',
           "Each arm's study (`config/study_<arm>.yaml`, the Fig. 2 move by the rule above, Latin hypercube over "
           "omega_p, omega_o, zeta_p, zeta_o, C0 and the start's self-motion; `docs/study/<arm>/`). Shares of the "
           "unsaturated trials; the paper arm's rule is that of `docs/study/fig2/` applied to this arm's trials.", '',
           '| arm | trials (unsaturated) | orientation only | position only | both | neither | its rule (accuracy) '
           "| the paper arm's rule here |", '| --- | ---: | ---: | ---: | ---: | ---: | --- | --- |']
    for r in rows:
        sh = r['shares']
        own = '; '.join(f"{ch}: {rule(r['rule'][ch])} ({100 * r['rule'][ch]['accuracy']:.0f} %)"
                        for ch in ('position', 'orientation'))
        theirs = '; '.join(f"{ch}: {rule(r['paper_rule'][ch])} ({100 * r['paper_rule'][ch]['accuracy_here']:.0f} %)"
                           for ch in ('position', 'orientation'))
        out.append(f"| {r['arm']} | {r['trials']} ({r['linear_trials']}) | {100 * sh['orientation_only']:.0f} % | "
                   f"{100 * sh['position_only']:.0f} % | {100 * sh['both']:.0f} % | {100 * sh['neither']:.0f} % | "
                   f"{own} | {theirs} |")
    return out + ['']
