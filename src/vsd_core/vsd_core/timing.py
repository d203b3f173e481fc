"""The 1 kHz wait of the real-time sim (ROS-free), shared with the benchmark's bare timing loop."""
import time

SPIN_S = 3e-4   # the last 0.3 ms are spun: time.sleep alone overshoots by ~0.1 ms or more


def sleep_until(deadline, spin=SPIN_S):
    """Return at `deadline` (time.perf_counter() seconds): sleep most of the way, then spin."""
    remaining = deadline - time.perf_counter()
    if remaining > spin:
        time.sleep(remaining - spin)
    while time.perf_counter() < deadline:
        pass
