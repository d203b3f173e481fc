"""Validation of effort commands before they reach the physics (ROS-free).

A command that would put NaN or a wrong-sized vector into MuJoCo is rejected whole (the sim keeps
the last good one); a finite command beyond the effort limits is clamped joint by joint.
"""
from __future__ import annotations

import numpy as np


class CommandError(ValueError):
    """The command is unusable; the message says why."""


def check_command(names, effort, joint_names, limits):
    """Return (tau, clamped) for a command, in `joint_names` order; raise CommandError if bad.

    names: the command's joint names (empty = already in `joint_names` order).
    effort: joint torques, N m. limits: symmetric effort limits, N m, shape (n,).
    """
    n = len(joint_names)
    if len(effort) != n:
        raise CommandError(f"expected {n} efforts, got {len(effort)}")
    tau = np.asarray(effort, dtype=float)
    if len(names):
        if len(names) != n or set(names) != set(joint_names):
            raise CommandError(f"joint names {list(names)} do not match {list(joint_names)}")
        if list(names) != list(joint_names):
            order = {name: i for i, name in enumerate(names)}
            tau = tau[[order[name] for name in joint_names]]
    # ndarray methods rather than np.all / np.clip: this runs at 1 kHz and those wrappers
    # cost more than the arithmetic.
    if not np.isfinite(tau).all():
        raise CommandError(f"non-finite effort {tau.tolist()}")
    clipped = np.minimum(np.maximum(tau, -limits), limits)
    return clipped, bool((clipped != tau).any())
