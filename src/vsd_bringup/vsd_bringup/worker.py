"""One run of the demo in a process of its own: the child that `vsd_bringup.parallel` starts.

    python -m vsd_bringup.worker SPEC.json EVENT_FD

SPEC.json: the run (a plan entry), the bags directory, the config directory, the duration (or
null), the DDS domain (or null: the first free one of `vsd_bringup.domain`; `claimed`: the
parent holds it, this is the reason to show), figures, verbose,
and where to write the analyzed run (a pickle of `vsd_bag.analyze.Run`). The run goes on its
DDS domain (claimed here unless the parent holds it), records its bag (`runs.record_run`, which
looks again that no other node is there), analyzes it and writes the bag's report. What
it does goes to the parent as JSON lines on the inherited pipe EVENT_FD (so nothing the nodes
or libraries print on stdout can be mistaken for an event):

    {"event": "domain", "reason": ...}        the domain claimed
    {"event": "progress", "t": ..., "wall": ...}   sim time, wall time of the run so far, s
    {"event": "phase", "phase": "analyzing"}
    {"event": "done", "wall": ...}
    {"event": "error", "message": ...}

Exit status: 0 done, 130 stopped (SIGINT/SIGTERM: the bag is closed complete), 1 failed (the
error event says why). Its logs (WARN and above unless verbose) go to its stderr.
"""
from __future__ import annotations

import json
import os
import pickle
import sys
import time
from pathlib import Path

EXIT_DONE, EXIT_FAILED, EXIT_STOPPED = 0, 1, 130
QUIET = ('sim', 'controller', 'goal', 'recorder', 'params')


class Events:
    """JSON lines to the parent; a parent gone (broken pipe) does not stop the run."""

    def __init__(self, fd):
        self._f = os.fdopen(fd, 'w', buffering=1) if fd is not None else None

    def __call__(self, event, **fields):
        if self._f is None:
            return
        try:
            self._f.write(json.dumps(dict(event=event, **fields)) + '\n')
        except (BrokenPipeError, OSError):
            self._f = None


def work(spec, events):
    """Claim a domain, record, analyze; return the exit status."""
    import rclpy
    from vsd_bag import analyze
    from vsd_bringup import domain, runs
    from vsd_ros.signals import stop_on_signals

    if not spec.get('verbose'):
        for name in QUIET:
            rclpy.logging.set_logger_level(name, rclpy.logging.LoggingSeverity.WARN)
    run = spec['run']
    out = Path(spec['output'])
    stepping = []     # wall time of the first progress call: the sim was resumed then

    def progress(sim_time):
        # The same wall as the run's summary (runs.record_run: from the resume on), so the
        # real-time factor of the progress line is the summary's, not diluted by the set-up.
        if not stepping:
            stepping.append(time.monotonic())
        events('progress', t=sim_time, wall=time.monotonic() - stepping[0])
    try:
        # Ctrl-C ends the run between two executor turns: its bag is closed complete.
        with stop_on_signals() as stop, _domain(spec) as dds:
            events('domain', id=dds.id, reason=dds.reason)
            bag, wall = runs.record_run(run, out, spec['config_dir'], spec.get('duration'),
                                        stop=stop, domain_id=dds.id, progress=progress)
            if stop:
                return EXIT_STOPPED
        events('phase', phase='analyzing')
        result = analyze.Run(bag, label=run['name']).analyze()
        analyze.write_report([result], bag / 'report', make_figures=spec.get('figures', True))
        with open(spec['result'], 'wb') as f:
            pickle.dump(result, f)
        events('done', wall=wall)
        return EXIT_DONE
    except KeyboardInterrupt:
        return EXIT_STOPPED
    except (domain.DomainBusy, RuntimeError) as exc:
        events('error', message=str(exc))
        return EXIT_FAILED


def _domain(spec):
    """The run's DDS domain: one the parent holds for it (`claimed`), else claimed here."""
    import contextlib
    from vsd_bringup import domain
    if spec.get('claimed'):
        return contextlib.nullcontext(domain.Claim(spec['domain_id'], None, spec['claimed']))
    return domain.claim(spec.get('domain_id'))


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        print(__doc__.split('\n\n')[1], file=sys.stderr)
        return 2
    spec = json.loads(Path(argv[0]).read_text())
    return work(spec, Events(int(argv[1])))


if __name__ == '__main__':
    sys.exit(main())
