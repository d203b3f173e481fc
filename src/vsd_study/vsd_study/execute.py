"""Running a study: serially in this process or on Ray (a local instance by default, a cluster
with ``address``), with a progress line, the results appended as trials finish, resume, Ctrl-C.

Every trial is :func:`vsd_study.trial.run_trial`, a pure function of (study, scenario, point):
a Ray worker anywhere gives the numbers a serial run gives. Trials whose key is already in the
table are not run again (resume). Grid, random and Latin-hypercube studies submit their fixed
points; an Optuna study asks ``sampler.batch`` points at a time, runs them, and tells the
results in trial order, so its sequence does not depend on which worker finishes first.
"""
from __future__ import annotations

import contextlib
import logging
import math
import os
import re
import socket
import sys
import time
from pathlib import Path

from vsd_ros.signals import stop_on_signals
from vsd_study import table as table_mod
from vsd_study.spec import trial_key
from vsd_study import trial as trial_mod

# Ray: no usage statistics sent anywhere, no dashboard, quiet workers.
os.environ.setdefault('RAY_USAGE_STATS_ENABLED', '0')
os.environ.setdefault('RAY_DISABLE_DOCKER_CPU_WARNING', '1')


class ExecutionError(RuntimeError):
    """Ray could not be started or reached (the message says why and what to do)."""


class Interrupted(Exception):
    """Ctrl-C / SIGTERM: the study stopped; finished trials are in the table."""


# ---- progress --------------------------------------------------------------------------------
class Progress:
    """``study NAME [#####.....] 37/100 done, 2 failed, 3.1 trials/s, ETA 20 s`` on stderr,
    rewritten in place on a terminal, every 5 s otherwise."""

    def __init__(self, name, total, skipped=0, stream=None, enabled=True):
        self.name, self.total, self.skipped = name, total, skipped
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.tty = getattr(self.stream, 'isatty', lambda: False)()
        self.done = self.failed = 0
        self.t0 = time.monotonic()
        self._last = -math.inf

    def update(self, row=None, force=False):
        if row is not None:
            self.done += 1
            self.failed += row['status'] != 'ok'
        if not self.enabled:
            return
        now = time.monotonic()
        if not (self.tty or force or now - self._last >= 5.0):
            return
        self._last = now
        elapsed = now - self.t0
        rate = self.done / elapsed if elapsed > 0 else 0.0
        left = self.total - self.skipped - self.done
        eta = f'{left / rate:.0f} s' if rate > 0 else '?'
        width = 30
        frac = (self.skipped + self.done) / self.total if self.total else 1.0
        bar = '#' * int(round(width * frac)) + '.' * (width - int(round(width * frac)))
        resumed = f' ({self.skipped} from the table)' if self.skipped else ''
        line = (f'study {self.name} [{bar}] {self.skipped + self.done}/{self.total} done{resumed}, '
                f'{self.failed} failed, {rate:.2f} trials/s, ETA {eta}')
        self.stream.write(('\r' + line + '\x1b[K') if self.tty else line + '\n')
        self.stream.flush()

    def close(self):
        self.update(force=True)
        if self.enabled and self.tty:
            self.stream.write('\n')
            self.stream.flush()


# ---- executors -------------------------------------------------------------------------------
class SerialExecutor:
    """Runs the trials one after the other in this process (for tests, benchmarks, debugging)."""

    workers = 1

    def submit(self, study, scenario, point, index):
        return trial_mod.run_trial(study, scenario, point, index)

    def map(self, study, jobs, stop):
        for scenario, point, index in jobs:
            if stop:
                return
            yield self.submit(study, scenario, point, index)

    def close(self):
        pass


def _remote_trial(study, scenario, point, index):
    import ray
    row = trial_mod.run_trial(study, scenario, point, index)
    row['node'] = ray.get_runtime_context().get_node_id()    # which Ray node ran it (not a number)
    return row


# The workspace's pure-Python packages a trial imports: shipped to every node of a cluster in
# the job's runtime_env (py_modules), so a node needs only the wheels, not this workspace.
SHIPPED_PACKAGES = ('vsd_study', 'vsd_core', 'vsd_controller', 'vsd_bag', 'vsd_ros')
TRIAL_RETRIES = 3        # a trial whose node or worker dies runs again (elsewhere) this often


def _probe_node():
    """Runs on one node: the versions whose differences would change a trial's numbers."""
    import ray
    import mujoco
    import numpy
    from vsd_study import trial  # noqa: F401  (the trial's own imports)
    return {'node': ray.get_runtime_context().get_node_id(), 'mujoco': mujoco.__version__,
            'numpy': numpy.__version__, 'python': sys.version.split()[0], 'compiled law': _compiled_law()}


def _compiled_law():
    """Whether this process runs the trials' law compiled (vsd_controller._fastlaw loaded, shipped
    with the package) or its numpy reference: the two differ in the last bits."""
    from vsd_controller import fast_law
    return 'loaded' if fast_law.BUILD_ERROR is None else 'not loaded'


def _import_error(exc):
    """The missing module's name when a Ray error comes from a worker that could not import a
    trial's code (a ModuleNotFoundError / ImportError in the task, or in unpickling the task's
    function, which Ray reports only as text), else None."""
    seen = set()
    e = exc
    while e is not None and id(e) not in seen:
        seen.add(id(e))
        if isinstance(e, ImportError):
            return e.name or str(e)
        e = getattr(e, 'cause', None) or e.__cause__ or e.__context__
    found = re.search(r"(?:ModuleNotFoundError|ImportError): No module named '([^']+)'", str(exc))
    return found.group(1) if found else None


def _missing(name, where):
    return ExecutionError(
        f'{where} cannot import {name!r}: every node of the cluster needs the pinned wheels of '
        f'requirements.txt in the Python that runs `ray start` (the vsd packages travel with the '
        f'study); install them there and start the node again. Not a trial failure: a rerun alone '
        f'cannot fix it')


def _token_available():
    """A Ray auth token this process would send: RAY_AUTH_TOKEN, RAY_AUTH_TOKEN_PATH or
    Ray's default file ~/.ray/auth_token (what `ray start --head` creates and reads)."""
    if os.environ.get('RAY_AUTH_TOKEN'):
        return True
    path = os.environ.get('RAY_AUTH_TOKEN_PATH') or str(Path.home() / '.ray' / 'auth_token')
    return os.path.isfile(path)


def _auth_help(address):
    return (f'the Ray head at {address} answers but refused this client (Ray says only "Failed to '
            f'connect"; the usual cause is token authentication: a missing or other token). Set '
            f'RAY_AUTH_MODE=token and the head\'s token (`ray get-auth-token` on the head prints it) '
            f'in RAY_AUTH_TOKEN or in a file named by RAY_AUTH_TOKEN_PATH, here and on every node '
            f'(docs/STUDY.md, "A cluster of several machines")')


def check_address(address, timeout=5.0):
    """A clear error unless something listens at ``host:port`` (before Ray's own, slow retries)."""
    if address in (None, '', 'auto', 'local') or address.startswith('ray://'):
        return
    host, _, port = address.rpartition(':')
    if not host or not port.isdigit():
        raise ExecutionError(f'--address {address!r}: expected HOST:PORT of a Ray head (e.g. 10.0.0.5:6379)')
    try:
        with socket.create_connection((host, int(port)), timeout=timeout):
            pass
    except OSError as exc:
        raise ExecutionError(f'--address {address}: cannot reach a Ray head there ({exc.strerror or exc}); '
                             f'start one with `ray start --head` or drop --address for a local Ray') from None


class RayExecutor:
    """Trials as Ray tasks (one CPU each). ``address=None``: start a private local Ray with
    ``workers`` CPUs (default: all cores), shut down at :meth:`close`; otherwise join the
    cluster at ``address``: the workspace's packages travel in the job's ``runtime_env``
    (``py_modules``), every node is checked first (it imports the trial's code and has the
    driver's MuJoCo and NumPy, else one clear error), and a trial whose node dies runs again
    elsewhere (``TRIAL_RETRIES``)."""

    def __init__(self, workers=None, address=None, connect_timeout=5.0, probe_timeout=120.0):
        try:
            import ray
        except ImportError as exc:               # pragma: no cover - pinned in requirements.txt
            raise ExecutionError(f'Ray is not installed ({exc}); pip install ray') from None
        self.ray = ray
        self.owned = False
        t0 = time.monotonic()
        check_address(address, connect_timeout)
        kwargs = dict(include_dashboard=False, logging_level=logging.WARNING, log_to_driver=False,
                      configure_logging=True)
        try:
            if ray.is_initialized():
                self.owned = False               # a Ray the caller started (tests, notebooks)
            elif address:
                if 'RAY_AUTH_MODE' not in os.environ and _token_available():
                    # What `ray start --head` does with a token at hand: token mode. A client
                    # without it is refused by such a head ("InvalidAuthToken").
                    _enable_token_mode()
                ray.init(address=address, runtime_env=self.runtime_env(), **kwargs)
            else:
                # A private instance: Ray's default token authentication stays on; its notice
                # about it is not news to anyone here.
                with _quiet('ray._private.authentication.authentication_token_setup'):
                    ray.init(address='local', num_cpus=workers or os.cpu_count(), **kwargs)
                self.owned = True
        except Exception as exc:                 # Ray raises ConnectionError, RuntimeError, ...
            text = str(exc)
            chain = ' '.join(str(e) for e in (exc, exc.__cause__, exc.__context__) if e is not None)
            if address and ('uthenticat' in chain or 'InvalidAuthToken' in chain
                            or text.startswith('Failed to connect to Ray cluster')):
                # A head that answers on its port but refuses the connection: (almost always)
                # the token. Ray's own words are only "Failed to connect".
                raise ExecutionError(_auth_help(address)) from None
            raise ExecutionError(f'Ray did not start{" at " + address if address else ""}: '
                                 f'{text.splitlines()[0] if text else type(exc).__name__}') from None
        self.workers = max(1, int(ray.cluster_resources().get('CPU', 1)))
        if address:
            self.nodes = self._check_nodes(probe_timeout)
        self.startup_s = time.monotonic() - t0
        self._remote = ray.remote(num_cpus=1, max_retries=TRIAL_RETRIES)(_remote_trial)
        self.errors = 0

    @staticmethod
    def runtime_env():
        """The job's runtime_env: the workspace's packages (from where this process imports
        them) shipped to every node, and the environment every worker gets."""
        import importlib
        modules = [str(Path(importlib.import_module(n).__file__).parent) for n in SHIPPED_PACKAGES]
        return {'py_modules': modules,
                'env_vars': {'RAY_USAGE_STATS_ENABLED': '0', 'PYTHONDONTWRITEBYTECODE': '1'}}

    def _check_nodes(self, timeout):
        """Every alive node imports the trial's code with the driver's MuJoCo and NumPy, and runs
        the law compiled if the driver does (else numpy); one clear error naming the node
        otherwise. Returns {node id: its versions}."""
        import mujoco
        import numpy
        from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy
        ray = self.ray
        probe = ray.remote(num_cpus=0, max_retries=0)(_probe_node)
        nodes = {n['NodeID']: n.get('NodeManagerAddress', '?') for n in ray.nodes() if n.get('Alive')}
        refs = {probe.options(scheduling_strategy=NodeAffinitySchedulingStrategy(nid, soft=False)).remote(): nid
                for nid in nodes}
        found = {}
        for ref, nid in refs.items():
            where = f'Ray node {nid[:12]} at {nodes[nid]}'
            try:
                found[nid] = ray.get(ref, timeout=timeout)
            except ray.exceptions.GetTimeoutError:
                raise ExecutionError(f'{where} did not answer within {timeout:g} s (is it busy or '
                                     f'unreachable?)') from None
            except ray.exceptions.RayError as exc:
                err = _import_error(exc)
                if err is not None:
                    raise _missing(err, where) from None
                raise ExecutionError(f'{where} cannot run a trial: {str(exc).splitlines()[0][:300]}') from None
            want = {'mujoco': mujoco.__version__, 'numpy': numpy.__version__, 'compiled law': _compiled_law()}
            other = {k: (found[nid][k], v) for k, v in want.items() if found[nid][k] != v}
            if other:
                raise ExecutionError(f'{where} has {", ".join(f"{k} {a} (the driver: {b})" for k, (a, b) in other.items())}: '
                                     f'its trials would not give the numbers of this machine; install requirements.txt there')
        return found

    def map(self, study, jobs, stop):
        """Yields rows as the trials finish (any order); at most 2 x workers in flight."""
        ray = self.ray
        study_ref = ray.put(study)
        jobs = iter(jobs)
        pending = {}
        window = 2 * self.workers
        exhausted = False
        try:
            while True:
                while not exhausted and not stop and len(pending) < window:
                    job = next(jobs, None)
                    if job is None:
                        exhausted = True
                        break
                    scenario, point, index = job
                    ref = self._remote.remote(study_ref, scenario, point, index)
                    pending[ref] = job
                if not pending or stop:
                    return
                ready, _ = ray.wait(list(pending), num_returns=1, timeout=0.5)
                for ref in ready:
                    if stop:
                        return
                    scenario, point, index = pending.pop(ref)
                    try:
                        row = ray.get(ref)
                    except ray.exceptions.RayError as exc:
                        err = _import_error(exc)
                        if err is not None:          # a node that cannot run any trial
                            raise _missing(err, f'a Ray worker (trial {index})') from None
                        # The worker, not the trial, failed (killed, out of memory) more than
                        # TRIAL_RETRIES times: not a result, so not in the table; a rerun of the
                        # study runs this trial again.
                        self.errors += 1
                        print(f'study: trial {index} lost with its worker {TRIAL_RETRIES + 1} times '
                              f'({str(exc).splitlines()[0][:200]}); a rerun retries it', file=sys.stderr)
                        continue
                    yield row
        finally:
            # Trials still in flight are not cancelled: ray.cancel racing with a task's completion
            # can abort the driver in Ray's core worker ("Check failed: it !=
            # submissible_tasks_.end()", ray-project/ray#54798), seen on Ctrl-C here with exit 1
            # instead of 130. Their results are simply not read; Ray ends the tasks of a driver
            # that leaves (ownership), and close() shuts down the cluster we started.
            pending.clear()

    def close(self):
        if self.owned and self.ray.is_initialized():
            self.ray.shutdown()


def _enable_token_mode():
    """RAY_AUTH_MODE=token for this process, as Ray's own ``_enable_token_auth`` does it (the
    mode is cached in Ray's config, read again here)."""
    os.environ['RAY_AUTH_MODE'] = 'token'
    try:
        from ray._raylet import Config
        Config.initialize('')
    except (ImportError, AttributeError):      # pragma: no cover - another Ray: the env is enough
        pass


@contextlib.contextmanager
def _quiet(logger_name):
    """Ray's warnings from ``logger_name`` dropped while the block runs."""
    log = logging.getLogger(logger_name)
    level = log.level
    log.setLevel(logging.ERROR)
    try:
        yield
    finally:
        log.setLevel(level)


# ---- the study -------------------------------------------------------------------------------
def _jobs(study):
    """(scenario, point, index) of a fixed-point study, index = position in the study's order."""
    i = 0
    for point in study.points():
        for scenario in study.scenarios:
            yield scenario, point, i
            i += 1


def remaining(study, output):
    """How many trials of ``study`` are not yet in the table ``output`` (a fresh table: all)."""
    done = set()
    if Path(output).is_file():
        done = {r['key'] for r in table_mod.read(output)[1]}
    if study.sampler.kind == 'optuna':
        return max(0, study.sampler.trials - len(done))
    return sum(trial_key(study, s, p) not in done for s, p, _ in _jobs(study))


def run_study(study, output, executor=None, progress=True, stream=None):
    """Run ``study`` into the CSV ``output``; returns a summary dict. Trials already in the table
    are skipped. Raises :class:`Interrupted` on Ctrl-C/SIGTERM after closing the table."""
    columns = trial_mod.columns(study)
    executor = executor or SerialExecutor()
    total = study.trial_count() * len(study.scenarios)
    with table_mod.Table(output, columns, optional=trial_mod.RUN_COLUMNS) as table, stop_on_signals() as stop:
        if study.sampler.kind == 'optuna':
            summary = _run_optuna(study, table, executor, stop, total, progress, stream)
        else:
            jobs = list(_jobs(study))
            todo = [j for j in jobs if trial_key(study, j[0], j[1]) not in table.done]
            bar = Progress(study.name, total, skipped=total - len(todo), stream=stream, enabled=progress)
            for row in executor.map(study, todo, stop):
                table.append(row)
                bar.update(row)
            bar.close()
            summary = {'total': total, 'run': bar.done, 'failed': bar.failed,
                       'resumed': total - len(todo), 'wall_s': time.monotonic() - bar.t0}
        if stop:
            raise Interrupted(f'interrupted: {len(table.done)} of {total} trials finished and kept in '
                              f'{output}; run the same command again to resume')
    return summary


def _run_optuna(study, table, executor, stop, total, progress, stream):
    import optuna
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    obj = study.objective
    dists = {p.name: optuna.distributions.FloatDistribution(p.lo, p.hi, log=p.scale == 'log')
             for p in study.parameters}
    opt = optuna.create_study(direction=obj.direction)
    scenario = study.scenarios[0]
    penalty = 1e3 * study.duration

    def value(row):
        v = row.get(obj.metric)
        v = float(v) if v is not None else math.nan
        return v if math.isfinite(v) else penalty

    def constraints(row):
        out = {}
        for col, op, limit in obj.constraints:
            v = row.get(col)
            v = float(v) if v is not None and math.isfinite(float(v)) else penalty
            out[col + op] = (v - limit) if op == '<=' else (limit - v)
        return out

    def tell(t, row):
        if row['status'] != 'ok':
            opt.tell(t, state=optuna.trial.TrialState.FAIL)
            return
        for k, c in constraints(row).items():
            t.set_constraint(k, c)
        opt.tell(t, value(row))

    # Resume: the finished trials of this study, in trial order, become Optuna's history.
    previous = sorted((r for r in table.done.values() if r.get('scenario') == scenario.name),
                      key=lambda r: r['trial'])
    for r in previous:
        params = {n: float(r[f'p_{n}']) for n in study.parameter_names}
        if r['status'] == 'ok':
            opt.add_trial(optuna.trial.create_trial(params=params, distributions=dists, value=value(r),
                                                    constraints=constraints(r)))
        else:
            opt.add_trial(optuna.trial.create_trial(params=params, distributions=dists,
                                                    state=optuna.trial.TrialState.FAIL))
    n_target = study.sampler.trials
    bar = Progress(study.name, n_target, skipped=len(previous), stream=stream, enabled=progress)
    while len(opt.trials) < n_target and not stop:
        n = min(study.sampler.batch, n_target - len(opt.trials))
        # Seeded per batch from the history size: the same history asks the same points.
        opt.sampler = optuna.samplers.TPESampler(seed=study.sampler.seed * 1_000_003 + len(opt.trials),
                                                 n_startup_trials=min(10, n_target))
        asked = [opt.ask(dists) for _ in range(n)]
        jobs, cached = [], {}
        for t in asked:
            point = {k: float(v) for k, v in t.params.items()}
            key = trial_key(study, scenario, point)
            if key in table.done:                     # the same point again: its row, no rerun
                cached[t.number] = table.done[key]
            else:
                jobs.append((scenario, point, t.number))
        rows = dict(cached)
        for row in executor.map(study, jobs, stop):
            table.append(row)
            bar.update(row)
            rows[int(row['trial'])] = row
        if stop:
            break
        for t in asked:                                # tell in trial order: deterministic
            tell(t, rows[t.number])
    bar.close()
    best = None
    try:
        best = {'trial': opt.best_trial.number, 'value': opt.best_trial.value, 'params': opt.best_trial.params}
    except ValueError:
        pass
    return {'total': n_target, 'run': bar.done, 'failed': bar.failed, 'resumed': len(previous),
            'wall_s': time.monotonic() - bar.t0, 'best': best}
