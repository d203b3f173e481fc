"""The sim's compiled per-step path (issue 21): command bytes to a checked torque, the step, the
state's bytes, each one C call on preallocated buffers (``vsd_sim/_step.c``,
``vsd_ros/_wire.c``).

The readable path stays the reference and the sim takes it for everything the compiled one does
not cover: :class:`FastStep` decodes only commands of the sim's own layout (its joint names in
its order, an empty ``frame_id``: what the controller sends); any other message, and any command
that is not finite, goes through ``wire.EffortCommandDecoder`` and
``commands.check_command`` (which says why). tests/test_fast_sim.py holds the two equal.
"""
from __future__ import annotations

import numpy as np

from vsd_ros import wire

try:
    from vsd_sim import _step
    MISSING = wire.COMPILED_MISSING
except ImportError as exc:          # a source tree without `colcon build`
    _step = None
    MISSING = f'vsd_sim._step not built ({exc}): stepping with the Python path (slower)'


class FastStep:
    """The compiled path of one sim's ``physics`` (a ``vsd_core.physics.Physics``), joints
    ``names``, symmetric effort ``limits`` (n,) N m. :meth:`create` gives None (and the reason
    in :data:`MISSING`) when the extensions are not built."""

    def __init__(self, physics, names, limits):
        n = len(names)
        self._model, self._data = physics.model, physics.data    # kept: the addresses' owners
        self._addresses = (physics.model._address, physics.data._address)
        self._command = wire.compiled(wire.EffortCommandEncoder(names))
        self._state = wire.compiled(wire.JointStateEncoder(names))
        self._limits = np.ascontiguousarray(limits, dtype=float)
        self._tau = np.zeros(n)                       # the command being decoded
        d = physics.data
        self._qpos, self._qvel, self._force = d.qpos, d.qvel, d.actuator_force   # views

    @classmethod
    def create(cls, physics, names, limits):
        return None if MISSING else cls(physics, names, limits)

    def command(self, data):
        """``(stamp ns, tau, clamped)`` of the ``effort_command`` bytes ``data`` (tau a new
        array: the held command outlives the next message), or None: another layout, or not
        finite (take the reference path, which says which)."""
        stamp = self._command.decode_into(data, self._tau)
        if stamp is None:
            return None
        verdict = _step.check(self._tau, self._limits)
        if verdict < 0:
            return None
        return stamp[0] * 1_000_000_000 + stamp[1], self._tau.copy(), verdict == 1

    def step(self, tau):
        """``Physics.step(tau)``: ctrl = tau, mj_step."""
        _step.step(*self._addresses, tau)

    def time_ns(self):
        """``round(data.time * 1e9)``: sim time, integer ns."""
        return _step.time_ns(self._addresses[1])

    def state(self, ns):
        """The ``joint_states`` bytes of the current state stamped ``ns`` (integer ns)."""
        sec, nanosec = divmod(ns, 1_000_000_000)
        return self._state.encode(sec, nanosec, self._qpos, self._qvel, self._force)
