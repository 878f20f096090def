"""Backends: the same rows on 1 or 2 local workers and on a real Dask cluster; dead workers'
runs are run again elsewhere.

The Dask test starts a real ``dask scheduler`` and two ``dask worker`` processes on loopback
(ephemeral ports, no dashboards). They stop by themselves if this process dies: the scheduler
after ``--idle-timeout`` without a client, the workers ``--death-timeout`` after losing it.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from ground.campaign.backends import DaskBackend, LocalPool
from ground.campaign.bundle import Bundle, bundle_of
from ground.campaign.execute import execute
from ground.campaign.spec import load_campaign
from tests.ground.campaign.helpers import assert_same_rows

ROOT = Path(__file__).resolve().parents[3]
DATA = Path(__file__).with_name("data")
#: Wall seconds a Dask process gets to come up (importing distributed and numba: slow
#: machines need far more than this one).
START_S = 120.0


@pytest.fixture(scope="module")
def bundle() -> Bundle:
    return bundle_of(load_campaign(DATA / "small.toml"))


@pytest.fixture(scope="module")
def reference(bundle: Bundle) -> list[dict[str, Any]]:
    """The rows on one local worker."""
    pool = LocalPool(1)
    try:
        return list(pool.rows(bundle, range(4), sitl=False))
    finally:
        pool.close()


def test_two_local_workers_give_the_rows_of_one(
    bundle: Bundle, reference: list[dict[str, Any]]
) -> None:
    pool = LocalPool(2)
    try:
        rows = list(pool.rows(bundle, [3, 1, 0, 2], sitl=False))
    finally:
        pool.close()
    assert_same_rows(rows, reference, "2 workers against 1")
    assert len({r["worker"] for r in rows}) == 2, "want both workers used"


@pytest.mark.slow
@pytest.mark.integration
def test_sitl_processes_over_udp_give_the_headless_rows(
    bundle: Bundle, reference: list[dict[str, Any]]
) -> None:
    """The whole small campaign with --sitl: every row equals its headless row."""
    pool = LocalPool(2)
    try:
        rows = list(pool.rows(bundle, range(4), sitl=True))
    finally:
        pool.close()
    assert [r["error"] for r in rows] == [""] * 4, [r["traceback"] for r in rows]
    assert_same_rows(rows, reference, "--sitl against headless")


def test_a_killed_local_worker_has_its_runs_run_again(
    bundle: Bundle, reference: list[dict[str, Any]]
) -> None:
    pool = LocalPool(2)
    rows: list[dict[str, Any]] = []
    try:
        for row in pool.rows(bundle, range(4), sitl=False):
            if not rows:  # runs are in flight on both workers now: kill one of them
                victim = multiprocessing.active_children()[0]
                os.kill(victim.pid or 0, signal.SIGKILL)
            rows.append(row)
    finally:
        pool.close()
    assert pool.breaks >= 1, "want the dead worker noticed"
    assert_same_rows(rows, reference, "after a worker was killed")


def _dask(*args: str, log: Path) -> subprocess.Popen[bytes]:
    env = dict(os.environ, PYTHONPATH=str(ROOT))  # the workers import this checkout
    exe = str(Path(sys.executable).with_name("dask"))
    with log.open("wb") as fh:
        return subprocess.Popen([exe, *args], stdout=fh, stderr=subprocess.STDOUT, env=env)


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[tuple[str, list[subprocess.Popen[bytes]]]]:
    """A scheduler and two workers on loopback: (address, [worker processes])."""
    info = tmp_path / "scheduler.json"
    procs = [_dask("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                   "--scheduler-file", str(info), "--idle-timeout", "300",
                   log=tmp_path / "scheduler.log")]  # fmt: skip
    try:
        deadline = time.monotonic() + START_S
        while not info.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert info.exists(), f"no scheduler within {START_S:g} s: {procs[0].args}"
        address = json.loads(info.read_text())["address"]
        for name in ("w1", "w2"):
            procs.append(_dask("worker", address, "--name", name, "--nthreads", "1",
                               "--no-nanny", "--no-dashboard", "--host", "127.0.0.1",
                               "--death-timeout", "60", log=tmp_path / f"{name}.log"))  # fmt: skip
        yield address, procs[1:]
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in procs:
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()


def _wait_for_workers(backend: DaskBackend, count: int) -> None:
    backend.client.wait_for_workers(count, timeout=START_S)


@pytest.mark.slow
@pytest.mark.integration
def test_a_dask_cluster_gives_the_local_rows_and_survives_a_killed_worker(
    cluster: tuple[str, list[subprocess.Popen[bytes]]], bundle: Bundle,
    reference: list[dict[str, Any]],
) -> None:  # fmt: skip
    address, workers = cluster
    backend = DaskBackend(scheduler=address)
    try:
        _wait_for_workers(backend, 2)
        assert backend.workers == 2
        # Every worker imports and loads the kernels first (one run each), so that a worker
        # slow to start on a loaded machine does not leave the other one every run.
        backend.client.run(execute, bundle, 0, sitl=False)
        rows = list(backend.rows(bundle, range(4), sitl=False))
        assert_same_rows(rows, reference, "Dask against the local pool")
        # Dask places four short runs as it likes (a loaded CI machine once saw all four on
        # one worker); a backend that only ever used one would stay at one in three batches.
        batches = [sorted({r["worker"] for r in rows})]
        while len(set().union(*batches)) < 2 and len(batches) < 3:
            more = list(backend.rows(bundle, range(4), sitl=False))
            assert_same_rows(more, reference, "Dask against the local pool, again")
            batches.append(sorted({r["worker"] for r in more}))
        assert len(set().union(*batches)) == 2, f"want both Dask workers used got {batches}"
        again: list[dict[str, Any]] = []
        for row in backend.rows(bundle, range(4), sitl=False):
            if not again:
                workers[0].kill()  # mid-campaign: its runs must go to the other worker
            again.append(row)
        assert workers[0].wait(timeout=10) != 0
        assert_same_rows(again, reference, "Dask after a worker was killed")
    finally:
        backend.close()


#: Wall seconds a worker whose parent is gone may take to end (it looks every 0.05 s here).
ORPHAN_END_S = 30.0


def test_a_worker_ends_itself_once_its_campaign_process_is_gone() -> None:
    """``exit_with_parent``: the pool's workers do not outlive a campaign killed outright."""
    from tests.ground.campaign.helpers import wait_with_parent_watch

    ctx = multiprocessing.get_context("spawn")
    orphan = ctx.Process(target=wait_with_parent_watch, args=(os.getpid() + 4_000_000, 0.05))
    kept = ctx.Process(target=wait_with_parent_watch, args=(os.getpid(), 0.05))
    orphan.start()
    kept.start()
    try:
        orphan.join(timeout=ORPHAN_END_S)
        assert orphan.exitcode == 1, (f"want the worker of a gone parent ended (exit 1) within "
                                      f"{ORPHAN_END_S:g} s got {orphan.exitcode}")  # fmt: skip
        time.sleep(0.5)
        assert kept.is_alive(), "want a worker whose parent is there still running"
    finally:
        for p in (orphan, kept):
            if p.is_alive():
                p.kill()
            p.join()
