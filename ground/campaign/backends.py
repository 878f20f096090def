"""Where runs execute: a local process pool, or Dask distributed. Rows come back as they finish.

Both run :func:`ground.campaign.execute.execute` (a pure function of the bundle and the run
index), so the rows do not depend on the backend, the worker count or the order.

* :class:`LocalPool`: ``concurrent.futures.ProcessPoolExecutor`` with ``spawn`` workers
  (default: one per core), at most two runs per worker queued. A worker that dies (killed,
  out of memory) breaks the pool: the runs it held are queued again on a fresh pool, and a
  run that was in flight through ``MAX_DEATHS`` breaks becomes an error row. A worker whose
  campaign process is gone (killed outright) ends itself (``exit_with_parent``).
* :class:`DaskBackend`: a ``distributed.Client`` on a scheduler (``tcp://HOST:8786``) or on
  a local cluster of N worker processes. Dask's scheduler moves the runs of a worker that
  dies to the others; a run whose workers died ``distributed.scheduler.allowed-failures``
  times (3) arrives as ``KilledWorker`` and becomes an error row.
"""

from __future__ import annotations

import concurrent.futures as cf
import importlib
import logging
import multiprocessing
import os
import threading
import time
import uuid
from collections import Counter, deque
from collections.abc import Iterator, Sequence
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Protocol

from ground.campaign.bundle import Bundle
from ground.campaign.execute import execute, failed_row

log = logging.getLogger(__name__)
#: Pool breaks a run may be in flight through before it counts as the cause (an error row).
MAX_DEATHS = 3
#: Runs queued per worker (keeps every worker busy; a break re-queues little).
QUEUED_PER_WORKER = 2
#: How often a pool worker looks whether its campaign process is still there (wall s).
PARENT_POLL_S = 1.0


class Backend(Protocol):
    """Runs a campaign's runs and yields their rows as they finish."""

    @property
    def workers(self) -> int:
        """How many runs execute at once."""
        ...

    def rows(self, bundle: Bundle, runs: Sequence[int], *, sitl: bool) -> Iterator[dict[str, Any]]:
        """Every run's row, in the order they finish."""
        ...

    def close(self) -> None:
        """Stop the workers (idempotent)."""
        ...


def default_workers() -> int:
    """One worker per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def exit_with_parent(parent: int, poll_s: float = PARENT_POLL_S) -> None:
    """A pool worker's initializer: end the worker once process ``parent`` is gone.

    A campaign stopped by Ctrl-C or a signal ends its workers itself (``LocalPool.close``);
    one killed outright (SIGKILL, out of memory) cannot, and its workers would go on with runs
    nobody saves. Its worker sees its parent change and exits (code 1) within ``poll_s``.
    """

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(poll_s)
        os._exit(1)

    threading.Thread(target=watch, name="campaign-parent", daemon=True).start()


class LocalPool:
    """Runs on local worker processes (see the module docstring)."""

    def __init__(self, workers: int | None = None) -> None:
        self._workers = workers or default_workers()
        self._pool: cf.ProcessPoolExecutor | None = None
        self.breaks = 0  # times a worker died and the pool was rebuilt

    @property
    def workers(self) -> int:
        """Worker processes."""
        return self._workers

    def _fresh(self) -> cf.ProcessPoolExecutor:
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
        ctx = multiprocessing.get_context("spawn")  # no fork of a process with threads
        self._pool = cf.ProcessPoolExecutor(max_workers=self._workers, mp_context=ctx,
                                            initializer=exit_with_parent,
                                            initargs=(os.getpid(),))  # fmt: skip
        return self._pool

    def rows(self, bundle: Bundle, runs: Sequence[int], *, sitl: bool) -> Iterator[dict[str, Any]]:
        """Every run's row as it finishes; dead workers' runs are run again."""
        todo, deaths = deque(runs), Counter[int]()
        flying: dict[cf.Future[dict[str, Any]], int] = {}
        pool = self._pool or self._fresh()
        while todo or flying:
            broken: list[int] = []
            while todo and len(flying) < QUEUED_PER_WORKER * self._workers and not broken:
                index = todo.popleft()
                try:
                    flying[pool.submit(execute, bundle, index, sitl=sitl)] = index
                except BrokenProcessPool:
                    broken.append(index)
            done, _ = cf.wait(flying, return_when=cf.FIRST_COMPLETED) if flying else ((), ())
            for fut in done:
                index = flying.pop(fut)
                try:
                    yield fut.result()
                except BrokenProcessPool:
                    broken.append(index)
            if broken:
                broken += flying.values()  # every run the dead pool held
                flying.clear()
                yield from self._requeue(bundle, broken, todo=todo, deaths=deaths)
                pool = self._fresh()

    def _requeue(
        self, bundle: Bundle, broken: list[int], *, todo: deque[int], deaths: Counter[int]
    ) -> Iterator[dict[str, Any]]:
        """After a worker died: its runs to the front of the queue, or error rows."""
        self.breaks += 1
        log.warning("a worker died; running %d run(s) again", len(broken))
        for index in sorted(broken, reverse=True):
            deaths[index] += 1
            if deaths[index] < MAX_DEATHS:
                todo.appendleft(index)
            else:
                why = f"the worker running it died {MAX_DEATHS} times (killed, out of memory?)"
                yield failed_row(bundle, index, why)

    def close(self) -> None:
        """Stop the workers (running runs are abandoned: they are not saved)."""
        if self._pool is None:
            return
        # The executor has no public way to stop a running task: end its processes.
        procs = list((getattr(self._pool, "_processes", None) or {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            if proc.is_alive():
                proc.terminate()
        self._pool = None


class DaskBackend:
    """Runs on a Dask cluster (see the module docstring)."""

    def __init__(self, *, scheduler: str | None = None, workers: int | None = None) -> None:
        """Connect to ``scheduler``, or start a local cluster of ``workers`` processes."""
        self._dask: Any = importlib.import_module("distributed")  # untyped: Any
        self._cluster: Any = None
        if scheduler is None:
            self._cluster = self._dask.LocalCluster(
                n_workers=workers or default_workers(), threads_per_worker=1, processes=True,
                dashboard_address=":0",
            )  # fmt: skip
            self.client: Any = self._dask.Client(self._cluster)
        else:
            self.client = self._dask.Client(scheduler, timeout="30s")

    @property
    def workers(self) -> int:
        """Worker threads in the cluster now."""
        info = self.client.scheduler_info()
        return max(1, sum(int(w.get("nthreads", 1)) for w in info.get("workers", {}).values()))

    @property
    def dashboard(self) -> str | None:
        """The dashboard's address, if it has one."""
        link: str | None = getattr(self.client, "dashboard_link", None)
        return link

    def rows(self, bundle: Bundle, runs: Sequence[int], *, sitl: bool) -> Iterator[dict[str, Any]]:
        """Every run's row as it finishes (Dask retries the runs of dead workers)."""
        shared = self.client.scatter(bundle, broadcast=True, hash=False)
        tag = uuid.uuid4().hex[:8]
        futures = {self.client.submit(execute, shared, i, sitl=sitl, pure=False,
                                      key=f"remus-run-{i}-{tag}"): i for i in runs}  # fmt: skip
        try:
            for fut in self._dask.as_completed(futures):
                index = futures[fut]
                try:
                    yield fut.result()
                except self._dask.KilledWorker as exc:
                    yield failed_row(bundle, index, f"its workers died: {exc}")
                fut.release()
        finally:
            self.client.cancel(list(futures))

    def close(self) -> None:
        """Disconnect (and stop a local cluster)."""
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()
