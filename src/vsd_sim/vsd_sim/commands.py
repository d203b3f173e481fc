"""Validation of effort commands before they reach the physics (ROS-free).

A command that would put NaN or a wrong-sized vector into MuJoCo is rejected whole (the sim keeps
the last good one); a finite command beyond the effort limits is clamped joint by joint.
"""
from __future__ import annotations

import numpy as np


class CommandError(ValueError):
    """The command is unusable; the message says why."""


def check_command(names, effort, order, limits):
    """Return (tau, clamped) for a command, in joint order; raise CommandError if bad.

    names: the command's joint names (empty = already in joint order); order: the sim's
    `vsd_core.arm.JointOrder`. effort: joint torques, N m. limits: symmetric effort limits,
    N m, shape (n,).
    """
    n = len(order.names)
    if len(effort) != n:
        raise CommandError(f"expected {n} efforts, got {len(effort)}")
    tau = np.asarray(effort, dtype=float)
    if len(names):
        try:
            index = order.index(names)
        except ValueError as e:
            raise CommandError(str(e)) from None
        if index is not None:
            tau = tau[index]
    # ndarray methods rather than np.all / np.clip: this runs at 1 kHz and those wrappers
    # cost more than the arithmetic.
    if not np.isfinite(tau).all():
        raise CommandError(f"non-finite effort {tau.tolist()}")
    clipped = np.minimum(np.maximum(tau, -limits), limits)
    return clipped, bool((clipped != tau).any())
