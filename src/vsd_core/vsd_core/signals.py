"""Ctrl-C and SIGTERM as a request to stop, never as an exception in the middle of work.

Python's own SIGINT handler raises KeyboardInterrupt at whatever bytecode the main thread is
at: inside a subscription callback (the EventsExecutor then logs a FATAL callback error),
inside a bag write (the mcap Writer indexes a message before it writes it, so the chunk tears
and the bag becomes unreadable), inside a physics step. rclpy's own handler instead shuts the
context down from another thread, under a callback that may be publishing (a FATAL "publisher's
context is invalid"). Every vsd executable therefore starts rclpy without its signal handlers
and takes the signals with :func:`stop_on_signals`: the first one only sets a flag, the spin
loop checks it between two executor turns, and the program then closes what it holds and
shuts rclpy down itself. A second signal raises KeyboardInterrupt, to force a stop.
"""
import contextlib
import signal
import threading


class StopRequest:
    """What :func:`stop_on_signals` yields: ``requested`` (bool) and the ``signal`` number."""

    def __init__(self):
        self.requested = False
        self.signal = None

    def __bool__(self):
        return self.requested

    def _handle(self, signum, frame):
        if self.requested:
            raise KeyboardInterrupt   # the second Ctrl-C: stop now
        self.requested, self.signal = True, signum


@contextlib.contextmanager
def stop_on_signals(signals=(signal.SIGINT, signal.SIGTERM)):
    """Within: ``signals`` set the yielded :class:`StopRequest` instead of raising.

    Use with ``rclpy.init(..., signal_handler_options=SignalHandlerOptions.NO)`` and a spin
    loop that ends when the request is set. Restores the previous handlers on exit. Outside
    the main thread, where Python cannot set handlers, it only yields a request that stays
    False.
    """
    stop = StopRequest()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    previous = {s: signal.signal(s, stop._handle) for s in signals}
    try:
        yield stop
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
