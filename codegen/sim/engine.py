"""The Dask engine of the campaigns and the singularity maps: a cluster (local, or an existing one
by its scheduler's address), tasks submitted with one retry, their results gathered as they come
with a progress bar, and a task that fails or whose worker dies recorded as such, never lost.

A local cluster has one worker process per core, one thread each (the SIL is a subprocess and the
compiled functions hold the GIL: threads would not add throughput), and its scheduler retries a
task whose worker died once (``allowed_failures = 1``); a task that raises is retried once by
``retries = 1``. An existing cluster keeps its scheduler's setting (docs/campaigns.md says how to
start one with the same).
"""

from __future__ import annotations

import logging
import os
import sys
import uuid
from contextlib import contextmanager

from ..errors import ModelError

#: Times a task is run again after it raised, or after its worker died.
RETRIES = 1


class EngineError(ModelError):
    """The cluster cannot be started or reached."""


def default_workers():
    """One worker per core this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


@contextmanager
def dask_client(scheduler=None, workers=None):
    """A ``distributed.Client``: on a new local cluster of ``workers`` processes (one per core by
    default), or on the existing cluster whose scheduler is at ``scheduler`` (``tcp://host:8786``)."""
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as e:
            raise EngineError(f"cannot reach the Dask scheduler at {scheduler}: {e}") from e
        try:
            yield client
        finally:
            client.close()
        return
    n = workers or default_workers()
    # on loopback, no dashboard, the scheduler's HTTP server on a free port (not 8787: another
    # cluster on the machine may have it)
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None, silence_logs=logging.CRITICAL,
                           scheduler_kwargs={"allowed_failures": RETRIES, "dashboard": False,
                                             "dashboard_address": "127.0.0.1:0"})
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def progress_bar(done, total, width=40):
    """``[####....] 12 of 40`` for a carriage-return progress line."""
    filled = int(round(width * done / total)) if total else width
    return f"\r  [{'#' * filled}{'.' * (width - filled)}] {done} of {total}"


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
    """
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    token = uuid.uuid4().hex[:8]
    futures = [client.submit(function, spec, key=f"{function.__name__}-{token}-{i}", retries=RETRIES, pure=False)
               for i, spec in enumerate(specs)]
    index = {f.key: i for i, f in enumerate(futures)}
    results = [None] * len(specs)
    weights = [weight(spec) if weight else 1 for spec in specs]
    done = 0
    for future in as_completed(futures):
        i = index[future.key]
        try:
            results[i] = future.result()
        except KilledWorker:
            results[i] = failed(specs[i], f"its worker died {RETRIES + 1} times")
        except (KeyboardInterrupt, SystemExit):
            raise
        except BaseException as e:  # the task's own error after its retry, or cancelled: recorded
            results[i] = failed(specs[i], f"{type(e).__name__}: {e}")
        if on_result is not None:
            on_result(i, results[i])
        done += weights[i]
        if progress:
            sys.stderr.write(progress_bar(done, sum(weights)))
            sys.stderr.flush()
    if progress:
        sys.stderr.write("\n")
    return results
