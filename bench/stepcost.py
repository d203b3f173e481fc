"""Per-step cost of each node, measured inside its process: thread CPU time
(``time.thread_time_ns``, CLOCK_THREAD_CPUTIME_ID) around the node's 1 kHz callbacks (issue 21).

Installed from outside the nodes, so the same meter measures any commit (the 409c937 baseline
included) and the nodes carry no bench code: :func:`install` wraps, in ``rclpy.node.Node``,

- every subscription callback of a 1 kHz topic (``joint_states``, ``effort_command``,
  ``controller/state``), per node (``sim``, ``controller``, ``goal``, ``recorder``): in lockstep
  the sim's ``effort_command`` callback holds the whole step (decode, checks, command age,
  ``mj_step``, the state's encoding and publication);
- the sim's real-time step (``SimNode.step_held`` to the end of ``publish_state`` when called
  outside a callback: the stepping thread), part ``step``;
- ``mujoco.mj_step`` itself, or the compiled sim's step that calls it from C
  (``vsd_sim.fast.FastStep.step``: ctrl = tau, mj_step), part ``mj_step``, so the sim's cost
  beyond it can be told.

A callback inside a measured callback is not counted twice (per-thread depth). Each executor
thread also gives ``step_cost_executor_us``: its CPU time between its first and last measured
callback outside them, per callback (rclpy's take and dispatch, Fast DDS on that thread, the
other timers).

Two ways in: processes started with :func:`environment` (``VSD_STEP_COST_DIR`` set,
``bench/probe`` on ``PYTHONPATH``: its ``sitecustomize`` calls :func:`install_from_env`) write
``<nodes>-<pid>.json`` there at exit (:func:`collect` reads them); in one process,
:func:`install` then :func:`summary`. The modules are patched when first imported (or at once
if they are). Each sample costs two clock reads and a Python frame (~0.5-1 us on this VM),
inside the figure: on both sides of a comparison alike. Thread CPU time is robust to other
processes taking the core, not to a hypervisor's steal time: on a loaded VM compare within a run.
"""
from __future__ import annotations

import atexit
import importlib.abc
import importlib.machinery
import json
import os
import sys
import threading
import time
from pathlib import Path

ENV = 'VSD_STEP_COST_DIR'
PROBE = Path(__file__).resolve().parent / 'probe'
TOPICS = ('joint_states', 'effort_command', 'controller/state')
NODES = ('sim', 'controller', 'goal', 'recorder')
KEYS = ('step_cost_us', 'sim_beyond_mj_step_us', 'step_cost_parts_us', 'step_cost_executor_us')
_clock = time.thread_time_ns
_local = threading.local()
_meters = {}        # (node, part) -> Meter
_installed = [False]
_pending = {}                # module name -> its patch, applied when it is imported
_restore = []                # (owner, attribute, original) of every patch applied
_wrapped = []                # (sim class, its own step_held, publish_state)


class Meter:
    """Thread CPU ns of each call of one part of one node, and the span of its thread's CPU
    time they fall in."""

    __slots__ = ('samples', 'first_ns', 'last_ns', 'thread')

    def __init__(self):
        self.samples, self.first_ns, self.last_ns, self.thread = [], None, None, None

    def add(self, t0, t1):
        if self.first_ns is None:
            self.first_ns, self.thread = t0, threading.get_ident()
        self.last_ns = t1
        self.samples.append(t1 - t0)


def meter(node, part):
    key = (node, part)
    m = _meters.get(key)
    if m is None:
        m = _meters[key] = Meter()
    return m


def timed(m, fn):
    """``fn`` with its thread CPU time added to meter ``m`` (outermost measured call only)."""
    local = _local

    def wrapped(*args, **kwargs):
        if getattr(local, 'depth', 0):
            return fn(*args, **kwargs)
        local.depth = 1
        t0 = _clock()
        try:
            return fn(*args, **kwargs)
        finally:
            m.add(t0, _clock())
            local.depth = 0
    return wrapped


def _topic(name):
    return name.lstrip('/').replace('~/', '')


def _wrap_sim_step(cls, node):
    """The real-time step of the sim: step_held() .. publish_state() outside any callback."""
    if any(c is cls for c, _ in _wrapped):
        return
    step_held, publish_state, m = cls.step_held, cls.publish_state, meter(node, 'step')
    _wrapped.append((cls, (step_held, publish_state)))
    local = _local

    def step_held_timed(self, *a, **k):
        if not getattr(local, 'depth', 0):
            local.pending = _clock()
        return step_held(self, *a, **k)

    def publish_state_timed(self, *a, **k):
        try:
            return publish_state(self, *a, **k)
        finally:
            t0 = getattr(local, 'pending', None)
            if t0 is not None and not getattr(local, 'depth', 0):
                m.add(t0, _clock())
            local.pending = None
    cls.step_held, cls.publish_state = step_held_timed, publish_state_timed


def _patch_node(module):
    """rclpy.node.Node.create_subscription: the 1 kHz callbacks timed."""
    Node = module.Node
    create = Node.create_subscription

    def create_subscription(self, msg_type, topic, callback, *args, **kwargs):
        name = self.get_name()
        if _topic(topic) in TOPICS:
            part = 'callback' if name != 'recorder' else f'callback {_topic(topic)}'
            if name == 'sim' and hasattr(type(self), 'step_held'):
                _wrap_sim_step(type(self), name)
            callback = timed(meter(name, part), callback)
        return create(self, msg_type, topic, callback, *args, **kwargs)
    _set(Node, 'create_subscription', create_subscription)


def _patch_mujoco(module):
    _set(module, 'mj_step', _counted(module.mj_step))


def _patch_fast(module):
    """The compiled sim (issue 21) calls mj_step from C: its step (ctrl = tau, mj_step) instead."""
    if hasattr(module, 'FastStep'):
        _set(module.FastStep, 'step', _counted(module.FastStep.step))


PATCHES = {'rclpy.node': _patch_node, 'mujoco': _patch_mujoco, 'vsd_sim.fast': _patch_fast}


def _set(owner, name, value):
    _restore.append((owner, name, getattr(owner, name)))
    setattr(owner, name, value)


class _AfterImport(importlib.abc.MetaPathFinder):
    """Patches a module of PATCHES right after it is first imported: the probe runs at
    interpreter start (sitecustomize), before the node imports rclpy and mujoco (importing
    mujoco that early hangs in its GL library search)."""

    def find_spec(self, name, path, target=None):
        if name not in _pending:
            return None
        spec = importlib.machinery.PathFinder.find_spec(name, path)
        if spec is None or spec.loader is None or not hasattr(spec.loader, 'exec_module'):
            return None
        patch, exec_module = _pending.pop(name), spec.loader.exec_module

        def exec_and_patch(module):
            exec_module(module)
            patch(module)
        spec.loader.exec_module = exec_and_patch
        return spec


def install():
    """Meter the 1 kHz callbacks of every node created from now on (idempotent; undone by
    :func:`uninstall`): modules already imported are patched now, the others when imported."""
    if _installed[0]:
        return
    _installed[0] = True
    for name, patch in PATCHES.items():
        if name in sys.modules:
            patch(sys.modules[name])
        else:
            _pending[name] = patch
    if _pending and not any(isinstance(f, _AfterImport) for f in sys.meta_path):
        sys.meta_path.insert(0, _AfterImport())


def _counted(step):
    """``step`` (mj_step, or the compiled sim's step: ctrl = tau, mj_step) with its thread
    CPU time in the sim's part ``mj_step``, inside a measured callback too."""
    m = meter('sim', 'mj_step')

    def counted(*args):
        t0 = _clock()
        step(*args)
        m.add(t0, _clock())
    return counted


def uninstall():
    """Restore what :func:`install` wrapped (nodes created meanwhile keep their wrappers)."""
    _installed[0] = False
    _pending.clear()
    while _restore:
        owner, name, value = _restore.pop()
        setattr(owner, name, value)
    while _wrapped:
        cls, own = _wrapped.pop()
        cls.step_held, cls.publish_state = own


def raw(reset=False):
    """{node: {part: {samples, first_ns, last_ns, thread}}} of this process."""
    out = {}
    for (node, part), m in list(_meters.items()):
        if m.samples:
            out.setdefault(node, {})[part] = {'samples': list(m.samples), 'first_ns': m.first_ns,
                                              'last_ns': m.last_ns, 'thread': [os.getpid(), m.thread]}
        if reset:
            _meters.pop((node, part))
    return out


def dump(directory):
    """Write this process's meters to ``directory/<nodes>-<pid>.json``."""
    data = raw()
    if data:
        path = Path(directory) / f"{'+'.join(sorted(data))}-{os.getpid()}.json"
        path.write_text(json.dumps(data))


def install_from_env():
    """The probe's entry (``bench/probe/sitecustomize.py``): install and dump at exit when
    ``VSD_STEP_COST_DIR`` is set."""
    directory = os.environ.get(ENV)
    if directory:
        install()
        atexit.register(dump, directory)


def _pct(samples_ns):
    import numpy as np
    a = np.asarray(samples_ns, dtype=float) / 1e3
    p50, p99 = np.percentile(a, [50, 99])
    return {'p50': round(float(p50), 1), 'p99': round(float(p99), 1), 'n': int(a.size)}


def summarize(per_node, skip=0.1):
    """``step_cost_us`` from raw meters (one process's or merged): per node p50 / p99 of its
    per-step callbacks (the first ``skip`` of the samples dropped: start-up), the parts, the
    sim beyond mj_step, and per executor thread (named by its nodes) its CPU time between its
    first and last measured callback outside them, per callback, us."""
    parts, threads = {}, {}
    for node, node_parts in per_node.items():
        for part, d in node_parts.items():
            s = d['samples'][int(len(d['samples']) * skip):]
            if s:
                parts[f'{node}.{part}'] = _pct(s)
            if part.startswith('callback'):
                threads.setdefault(tuple(d['thread']), []).append((node, d))
    executor = {}
    for calls in threads.values():
        span = max(d['last_ns'] for _, d in calls) - min(d['first_ns'] for _, d in calls)
        n = sum(len(d['samples']) for _, d in calls)
        if n > 1:
            inside = sum(sum(d['samples']) for _, d in calls)
            name = '+'.join(sorted({node for node, _ in calls}))
            executor[name] = round((span - inside) / n / 1e3, 1)
    out = {}
    for node in NODES:
        keys = [k for k in parts if k.startswith(f'{node}.callback')]
        if node == 'sim' and 'sim.step' in parts:       # real time: step thread + command callback
            keys.append('sim.step')
        if keys:
            out[node] = {q: round(sum(parts[k][q] for k in keys), 1) for q in ('p50', 'p99')}
    result = {'step_cost_us': out, 'step_cost_parts_us': parts, 'step_cost_executor_us': executor}
    if 'sim' in out and 'sim.mj_step' in parts:
        result['sim_beyond_mj_step_us'] = {q: round(out['sim'][q] - parts['sim.mj_step'][q], 1)
                                           for q in ('p50', 'p99')}
    return result


def summary(reset=True):
    """:func:`summarize` of this process's meters (in-process benchmarks)."""
    return summarize(raw(reset=reset))


def collect(directory):
    """:func:`summarize` of the files the processes wrote into ``directory``."""
    merged = {}
    for path in sorted(Path(directory).glob('*.json')):
        for node, node_parts in json.loads(path.read_text()).items():
            merged.setdefault(node, {}).update(node_parts)
    return summarize(merged)


def environment(directory):
    """os.environ plus what makes a started process measure itself into ``directory``."""
    env = dict(os.environ)
    env[ENV] = str(directory)
    env['PYTHONPATH'] = os.pathsep.join(p for p in (str(PROBE), env.get('PYTHONPATH')) if p)
    return env
