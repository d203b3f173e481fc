"""Latency bookkeeping shared by the sim and the controller (ROS-free).

:class:`Window` collects one number per event (a command's age, a compute time, a period's
lateness) between two status messages and summarises them as p50 / p99 / max. One thread may
:meth:`~Window.add` while another calls :meth:`~Window.take`: the sample list is swapped
whole (a sample added during the swap lands in the next window, never lost twice).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Summary(NamedTuple):
    """p50, p99 and max of a window's samples (the samples' unit), and how many there were."""

    p50: float
    p99: float
    max: float
    count: int


EMPTY = Summary(0.0, 0.0, 0.0, 0)


class Window:
    """Samples since the last :meth:`take`; ``add`` is a bound ``list.append`` (hot path)."""

    def __init__(self):
        self._samples = []
        self.add = self._samples.append

    def take(self) -> Summary:
        """The summary of the samples added since the last call (:data:`EMPTY` if none); resets."""
        samples = self._samples
        self._samples = []
        self.add = self._samples.append
        return summarize(samples)


def summarize(samples):
    """The :class:`Summary` of a sequence of samples (:data:`EMPTY` if none)."""
    if not len(samples):
        return EMPTY
    a = np.asarray(samples, dtype=float)
    p50, p99 = np.percentile(a, [50, 99])
    return Summary(float(p50), float(p99), float(a.max()), len(a))
