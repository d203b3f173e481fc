"""The sim's compiled per-step path (issue 21): command bytes to a checked torque, the command
age rules, the step, the state's bytes, each one C call on preallocated buffers
(``vsd_sim/_step.c``, ``vsd_ros/_wire.c``).

The readable path stays the reference and the sim takes it for everything the compiled one does
not cover: :class:`FastStep` decodes only commands of the sim's own layout (its joint names in
its order, an empty ``frame_id``: what the controller sends); any other message, and any command
that is not finite, goes through ``wire.EffortCommandDecoder`` and
``commands.check_command`` (which says why). tests/test_fast_sim.py holds the two equal.
"""
from __future__ import annotations

import numpy as np

from vsd_core.latency import summarize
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
        """``(stamp ns, tau, clamped)`` of the ``effort_command`` bytes ``data`` (tau this
        object's buffer, valid until the next call: :class:`CommandAge` copies what it holds),
        or None: another layout, or not finite (take the reference path, which says which)."""
        stamp = self._command.decode_into(data, self._tau)
        if stamp is None:
            return None
        verdict = _step.check(self._tau, self._limits)
        if verdict < 0:
            return None
        return stamp[0] * 1_000_000_000 + stamp[1], self._tau, verdict == 1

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


class _Ages:
    """The reference's ``ages`` window: ``take()`` -> ``vsd_core.latency.Summary``, s."""

    def __init__(self, take_ages):
        self._take_ages = take_ages

    def take(self):
        return summarize(np.frombuffer(self._take_ages()))


if _step is not None:
    class CommandAge(_step.CommandAge):
        """``vsd_sim.command_age.CommandAge`` (the reference: same interface, same answers,
        tests/test_fast_sim.py) in C for ``n`` joints: an offered torque is copied into a held
        buffer, ``for_step`` copies it into an applied one and returns that, the ages go to a
        reused buffer: nothing allocated per step but the returned tuple."""

        def __init__(self, dt_ns, max_age_ns, n):
            super().__init__(int(dt_ns), int(max_age_ns), np.zeros(n), np.zeros(n))
            self.ages = _Ages(self.take_ages)

        def clear(self, floor_ns=-1):
            """As the reference: drop the held command; refuse commands stamped before ``floor_ns``."""
            super().clear(int(floor_ns))
