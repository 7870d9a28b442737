"""The Dask engine of the campaigns and the singularity maps: a cluster (local, or an existing one
by its scheduler's address), tasks submitted with one retry, their results gathered as they come
with a progress bar, and a task that fails or whose worker dies recorded as such, never lost.

A local cluster has one worker process per core, one thread each (the SIL is a subprocess and the
compiled functions hold the GIL: threads would not add throughput), and its scheduler retries a
task whose worker died once (``allowed_failures = 1``); a task that raises is retried once by
``retries = 1``. An existing cluster keeps its scheduler's setting (docs/campaigns.md says how to
start one with the same). The local cluster leaves out what only a dashboard would show
(:data:`LOCAL_CONFIG`), and its workers ignore SIGINT (blocked while they start): a Ctrl-C at a
terminal reaches every process of the command, and it is the client's to stop the workers
(:func:`run_tasks` gives back what finished, :func:`dask_client` shuts the cluster down).
"""

from __future__ import annotations

import logging
import os
import pickle
import signal
import sys
import uuid
from contextlib import contextmanager

from ..errors import Interrupted, ModelError
from ..interrupts import block_sigint, deferred_interrupts, restore_mask

#: Times a task is run again after it raised, or after its worker died.
RETRIES = 1
#: Dask settings of the local cluster: its periodic work for a dashboard (the workers' statistical
#: profiler, 100 samples a second; the event loops' health checks, 50 a second; the memory and
#: system monitors) and work stealing (the tasks are queued on the scheduler and handed out as
#: workers free up, so there is nothing to steal) left out (docs/campaigns.md, "Throughput").
LOCAL_CONFIG = {"distributed.worker.profile.enabled": False, "distributed.admin.tick.interval": "1s",
                "distributed.scheduler.work-stealing": False, "distributed.worker.memory.monitor-interval": "1s",
                "distributed.admin.system-monitor.interval": "2s"}


class EngineError(ModelError):
    """The cluster cannot be started or reached."""


def default_workers():
    """One worker per core this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


@contextmanager
def dask_client(scheduler=None, workers=None):
    """A ``distributed.Client``: on a new local cluster of ``workers`` processes (one per core by
    default), or on the existing cluster whose scheduler is at ``scheduler`` (``tcp://host:8786``).
    The client is closed and a local cluster shut down with the stop signals held back
    (:func:`codegen.interrupts.deferred_interrupts`), so a second Ctrl-C cannot leave its workers
    running."""
    from multiprocessing import resource_tracker

    from distributed import Client

    if scheduler:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as e:
            raise EngineError(f"cannot reach the Dask scheduler at {scheduler}: {e}") from e
        with _shut_down_after(client.close):
            yield client
        return
    # SIGINT blocked while the cluster starts: its workers inherit the block until they ignore
    # SIGINT (dask_setup), and a Ctrl-C meanwhile stops the command once the cluster can be shut
    # down (a worker stopped while it imports leaves the cluster unable to close cleanly).
    # multiprocessing's resource tracker, started with the first worker, unblocks SIGINT in the
    # thread that starts it: it is started before the block
    resource_tracker.ensure_running()
    mask = block_sigint()
    try:
        cluster = _local_cluster(workers or default_workers())
    except BaseException:
        restore_mask(mask)
        raise
    with _shut_down_after(cluster.close):
        restore_mask(mask)
        client = Client(cluster)
        with _shut_down_after(client.close):
            yield client


def _local_cluster(n):
    import dask
    from distributed import LocalCluster

    # on loopback, no dashboard, the scheduler's HTTP server on a free port (not 8787: another
    # cluster on the machine may have it); the workers run dask_setup below
    with dask.config.set(LOCAL_CONFIG):
        return LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                            dashboard_address=None, silence_logs=logging.CRITICAL, preload=[__name__],
                            scheduler_kwargs={"allowed_failures": RETRIES, "dashboard": False,
                                              "dashboard_address": "127.0.0.1:0"})


@contextmanager
def _shut_down_after(close):
    """Run the block, then ``close()`` with the stop signals held back: dropped if the block ended
    by an exception (the command is stopping already), raised again after it if not."""
    try:
        yield
    except BaseException:
        with deferred_interrupts(redeliver=False):
            close()
        raise
    with deferred_interrupts():
        close()


def dask_setup(worker):
    """Run by every worker of a local cluster as it starts (Dask's preload): ignore SIGINT, which
    a Ctrl-C sends to the whole foreground process group; the client stops the workers."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def progress_bar(done, total, width=40):
    """``[####....] 12 of 40`` for a carriage-return progress line."""
    filled = int(round(width * done / total)) if total else width
    return f"\r  [{'#' * filled}{'.' * (width - filled)}] {done} of {total}"


class TasksInterrupted(Interrupted):
    """:func:`run_tasks` stopped by a signal: ``results`` holds the results gathered before it, in
    the order of the specs, ``None`` for the tasks not done."""

    def __init__(self, signum, results):
        super().__init__(signum)
        self.results = results


def run_tasks(client, function, specs, failed, progress=True, on_result=None, weight=None):
    """Run ``function(spec)`` for every spec on the cluster, each at most ``1 + RETRIES`` times.

    Parameters
    ----------
    client : distributed.Client
    function : callable
        Importable on the workers (a module-level function of ``codegen``).
    specs : list
        One argument per task.
    failed : callable
        ``failed(spec, message)``: the result to record for a task that raised on its last try or
        whose workers died (the message says which).
    progress : bool
        A progress bar on standard error.
    on_result : callable, optional
        Called with ``(index, result)`` as each task ends (the tests kill a worker from it).
    weight : callable, optional
        What a spec counts for in the progress bar (``len`` for a chunk of runs); 1 by default.

    Returns
    -------
    list
        The results in the order of ``specs``: every task has one.

    Raises
    ------
    TasksInterrupted
        Ctrl-C (KeyboardInterrupt) or a stop signal (:class:`codegen.errors.Interrupted`) came
        while the tasks ran: the results gathered until then. The tasks not done are left to the
        client's closing (a local cluster is shut down; an existing one drops those not started).
    """
    from distributed import as_completed

    token = uuid.uuid4().hex[:8]
    # one graph for every task (a submit per task costs the scheduler a graph each), each task's
    # function and spec as one opaque pickle (:func:`run_packed`)
    futures = client.map(run_packed, [_packed(function, spec) for spec in specs],
                         key=[f"{function.__name__}-{token}-{i}" for i in range(len(specs))], retries=RETRIES, pure=False)
    index = {f.key: i for i, f in enumerate(futures)}
    results = [None] * len(specs)
    weights = [weight(spec) if weight else 1 for spec in specs]
    done, total = 0, sum(weights)
    try:
        for future in as_completed(futures):
            i = index[future.key]
            results[i] = _result_or_failure(future, specs[i], failed)
            if on_result is not None:
                on_result(i, results[i])
            done += weights[i]
            if progress:
                sys.stderr.write(progress_bar(done, total))
                sys.stderr.flush()
    except KeyboardInterrupt:
        raise TasksInterrupted(signal.SIGINT, results) from None
    except Interrupted as e:
        raise TasksInterrupted(e.signum, results) from None
    finally:
        if progress:
            sys.stderr.write("\n")
    return results


def _packed(function, spec):
    return pickle.dumps((function, spec), protocol=pickle.HIGHEST_PROTOCOL)


def run_packed(blob):
    """A task on a worker: ``function(spec)``, both from :func:`_packed`'s bytes. Dask walks the
    nested lists and dicts of a task's arguments, on the client and again on the scheduler (in the
    client's process on a local cluster); bytes it passes through as they are (docs/campaigns.md,
    "Throughput")."""
    function, spec = pickle.loads(blob)
    return function(spec)


def _result_or_failure(future, spec, failed):
    """A finished task's result, or what ``failed`` records for it: its worker died on every try,
    or its own error after its retry, or it was cancelled."""
    from distributed.scheduler import KilledWorker

    try:
        return future.result()
    except KilledWorker:
        return failed(spec, f"its worker died {RETRIES + 1} times")
    except (KeyboardInterrupt, SystemExit, Interrupted):
        raise
    except BaseException as e:  # the task's own error after its retry, or cancelled: recorded
        return failed(spec, f"{type(e).__name__}: {e}")
