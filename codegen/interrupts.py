"""Holding back Ctrl-C and the stop signals while something must end whole (the pair of a
campaign's result files, a cluster's shutdown), and a command that, once stopping, is not
stopped again."""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

from .errors import Interrupted

#: The signals a user or a batch system stops a command with (the CLI turns SIGTERM and SIGHUP
#: into :class:`codegen.errors.Interrupted`, SIGINT is KeyboardInterrupt).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


@contextmanager
def deferred_interrupts(redeliver=True):
    """Within the block SIGINT, SIGTERM and SIGHUP are noted instead of handled. On leaving it the
    handlers are restored and, if one came and ``redeliver`` is true, the first is raised again
    (so it acts as if it came just after the block); ``redeliver=False`` drops them (the command
    is already stopping for an earlier one).

    Outside the main thread (where no handler can be set) the block runs as it is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    noted = []
    previous = {signum: signal.signal(signum, lambda signum, frame: noted.append(signum)) for signum in STOP_SIGNALS}
    try:
        yield
    finally:
        _restore(previous)
    if noted and redeliver:
        signal.raise_signal(noted[0])


def _restore(previous):
    for signum, handler in previous.items():
        signal.signal(signum, signal.SIG_DFL if handler is None else handler)  # None: set outside Python


@contextmanager
def first_stop_only():
    """Within the block the first SIGINT, SIGTERM or SIGHUP stops the command as usual
    (KeyboardInterrupt for SIGINT, :class:`codegen.errors.Interrupted` for the others) and any
    later one is dropped: the command is stopping already and finishes its stop (``fbm campaign``
    writes the runs that finished and shuts its cluster down). SIGQUIT (Ctrl-\\) still ends it at
    once. Leaving the block restores the handlers. Outside the main thread the block runs as it is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    stopping = []

    def stop(signum, frame):
        if stopping:
            return
        stopping.append(signum)
        raise KeyboardInterrupt if signum == signal.SIGINT else Interrupted(signum)

    previous = {signum: signal.signal(signum, stop) for signum in STOP_SIGNALS}
    try:
        yield
    finally:
        _restore(previous)


def block_sigint():
    """Block SIGINT in this thread; returns the previous mask, for :func:`restore_mask`.

    The threads and the processes started from a thread that blocks it inherit the block, the
    processes through ``exec`` too: a Ctrl-C at a terminal, sent to every process of the command,
    stays pending in them instead of stopping a process that has not yet set its own handling (a
    Dask worker still importing). Restoring the mask delivers a pending SIGINT to this process.
    Where threads cannot block signals (no ``pthread_sigmask``), nothing is blocked.
    """
    if not hasattr(signal, "pthread_sigmask"):
        return None
    return signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})


def restore_mask(previous):
    """Undo :func:`block_sigint`: a SIGINT that came meanwhile is handled now."""
    if previous is not None:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)
