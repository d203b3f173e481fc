"""The 1 kHz clock of the real-time sim (ROS-free), shared with the benchmark's bare timing loop."""
import os
import time

SPIN_S = 3e-4   # the last 0.3 ms are spun: time.sleep alone overshoots by ~0.1 ms or more


def sleep_until(deadline, spin=SPIN_S):
    """Return at `deadline` (time.perf_counter() seconds): sleep most of the way, then spin."""
    remaining = deadline - time.perf_counter()
    if remaining > spin:
        time.sleep(remaining - spin)
    while time.perf_counter() < deadline:
        pass


def set_fifo(priority):
    """Run the calling thread at SCHED_FIFO `priority` (Linux; as ros2_control's
    thread_priority). Returns None, or why it was not permitted (no root, no rtprio limit)."""
    try:    # pid 0 = the calling thread
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (AttributeError, OSError) as e:
        return str(e)
    return None


def periodic(dt):
    """Yield ``(lateness s, missed)`` once per period `dt` (s), forever: wait for the next
    deadline with :func:`sleep_until`. A cycle more than one period late is missed, and the
    schedule restarts from now rather than bursting to catch up."""
    next_t = time.perf_counter() + dt
    while True:
        sleep_until(next_t)
        late = time.perf_counter() - next_t
        missed = late > dt
        if missed:
            next_t = time.perf_counter()
        next_t += dt
        yield late, missed
