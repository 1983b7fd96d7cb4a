"""Many independent runs on Dask: a local cluster on this machine, or an existing one.

``with cluster(scheduler=None, workers=None) as client`` starts a
``dask.distributed.LocalCluster`` (one single-threaded worker process per core: the
numeric libraries are not re-entrant across threads, and processes keep each worker's
caches its own) or connects to ``scheduler`` (``tcp://host:8786``) and leaves that
cluster as it is.  :func:`map_batches` submits tasks and yields their results as they
finish, with a progress line and ETA; with ``client=None`` it runs them in this process
(the serial reference the distributed runs are tested against).
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from fem.errors import InputError


class Progress:
    """``label  [ 120/1000] 12 %  3.1 s, ETA 22 s`` on one line of a stream, refreshed at
    most every ``every_s`` seconds (and at the end)."""

    def __init__(self, total: int, label: str, stream=None, every_s: float = 0.5):
        self.total, self.label, self.done = max(total, 0), label, 0
        self.stream = stream
        self.every_s = every_s
        self.t0 = time.perf_counter()
        self._last = -1.0

    def update(self, n: int = 1) -> None:
        self.done += n
        now = time.perf_counter()
        if self.stream is None or (now - self._last < self.every_s and self.done < self.total):
            return
        self._last = now
        el = now - self.t0
        eta = el / self.done * (self.total - self.done) if self.done else float("nan")
        pct = 100.0 * self.done / self.total if self.total else 100.0
        end = "\n" if self.done >= self.total else ""
        print(
            f"\r{self.label}  [{self.done:>{len(str(self.total))}}/{self.total}] {pct:3.0f} %  "
            f"{el:.1f} s, ETA {eta:.0f} s ",
            end=end,
            file=self.stream,
            flush=True,
        )


@contextmanager
def cluster(scheduler: str | None = None, workers: int | None = None, quiet: bool = True):
    """A ``dask.distributed.Client``: of a new local cluster, or of ``scheduler``.

    Raises:
        InputError: the scheduler cannot be reached (what, where, what to do).
    """
    import logging

    from dask.distributed import Client, LocalCluster

    if quiet:  # the cluster's own INFO lines would drown the progress line
        for name in ("distributed", "distributed.scheduler", "distributed.worker"):
            logging.getLogger(name).setLevel(logging.WARNING)
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=20)
        except (OSError, TimeoutError) as exc:
            raise InputError(
                f"cannot connect to the Dask scheduler: {exc}",
                f"--scheduler {scheduler}",
                "start one with 'dask scheduler' and workers with 'dask worker ADDRESS', or "
                "leave --scheduler out for a local cluster",
            ) from None
        try:
            yield client
        finally:
            client.close()
        return
    n = workers or os.cpu_count() or 1
    import dask

    # The workers' statistical profiler (a stack sample every 10 ms) and their system and
    # memory monitors took 25 % of a beam-model map's time (measured: 300 poses in 18.4 s
    # on one worker, 14.6 s without them, 14.5 s in a plain process); a local cluster is
    # ours, so the profiler is off and the monitors look every 1-2 s instead of 0.1-0.5 s
    # (an existing cluster, --scheduler, is left as it is).
    quiet_workers = dask.config.set(
        {
            "distributed.worker.profile.enabled": False,
            "distributed.admin.system-monitor.interval": "2s",
            "distributed.worker.memory.monitor-interval": "1s",
        }
    )
    with quiet_workers:  # read by the workers as they start: no global change here
        lc = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.WARNING,
        )
    client = Client(lc)
    try:
        yield client
    finally:
        client.close()
        lc.close()


def map_batches(
    fn: Callable[..., Any],
    args: Sequence[tuple],
    client=None,
    progress: bool = True,
    label: str = "runs",
    weights: Sequence[int] | None = None,
) -> Iterator[Any]:
    """``fn(*a)`` for every ``a`` of ``args``, yielded as each finishes (on ``client``, or
    here in order when None).  ``weights``: items per task, for the progress count.

    ``fn`` should catch its own failures and return them as data: an exception that
    escapes it stops the iteration (as it would serially).
    """
    w = list(weights) if weights is not None else [1] * len(args)
    bar = Progress(sum(w), label, sys.stderr if progress else None)
    if client is None:
        for a, k in zip(args, w, strict=True):
            out = fn(*a)
            bar.update(k)
            yield out
        return
    from dask.distributed import as_completed

    futures = [client.submit(fn, *a, pure=False) for a in args]
    weight = {f.key: k for f, k in zip(futures, w, strict=True)}
    try:
        for fut in as_completed(futures):
            out = fut.result()
            bar.update(weight[fut.key])
            yield out
    finally:
        client.cancel([f for f in futures if not f.done()])
