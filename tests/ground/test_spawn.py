"""ground/spawn.py: the wait for a SITL's first HEARTBEAT is long, says what it waits for, ends.

A first run after an install compiles the kernels before the first HEARTBEAT (seconds here,
minutes on a slow machine): the spawn must wait that long, say so, and then work with the
ordinary ACK timeout.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ground import spawn
from ground.spawn import SpawnError, spawn_sitl
from tests.sitl.sitl_client import REPO

#: Wall bound for the spawn to give up after its connect timeout (process start and stop).
GIVE_UP_SLACK_S = 30.0


def test_a_late_first_heartbeat_is_announced_and_the_wait_ends(monkeypatch):
    def silent(port: int, **_: object) -> list[str]:  # a SITL that never speaks
        return [sys.executable, "-c", "import time; time.sleep(120)"]

    monkeypatch.setattr(spawn, "sitl_command", silent)
    monkeypatch.setattr(spawn, "PROGRESS_AFTER_S", 0.2)
    monkeypatch.setattr(spawn, "PROGRESS_EVERY_S", 0.6)
    said: list[str] = []
    start = time.monotonic()
    with pytest.raises(SpawnError, match=r"SITL \(pid \d+\) sent no heartbeat within 2.5 s"):
        spawn_sitl(connect_timeout_s=2.5, progress=said.append)
    took = time.monotonic() - start
    assert took < 2.5 + GIVE_UP_SLACK_S, f"want the wait to end after 2.5 s got {took:.1f} s"
    assert said, "want a progress line while the first HEARTBEAT is late"
    assert said[0] == "waiting for the SITL (the first run compiles kernels)..."
    assert len(said) >= 2, f"want the line repeated with the time waited got {said}"
    assert said[1].startswith("waiting for the SITL ("), said
    assert " s) (the first run compiles kernels)..." in said[1], said


@pytest.mark.integration
@pytest.mark.slow
def test_a_cold_compile_connects_and_the_first_command_is_acked(monkeypatch, tmp_path: Path):
    cache = tmp_path / "numba-cache"  # empty: the SITL compiles every kernel first
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(cache))
    monkeypatch.setenv("REMUS_KERNEL_DIR", str(tmp_path / "no-kernels"))  # none ahead of time
    said: list[str] = []
    start = time.monotonic()
    sim = spawn_sitl(progress=said.append)  # default timeouts, as the CLI uses them
    try:
        up = time.monotonic() - start
        assert any(cache.rglob("*.nbi")), "want the kernels compiled into the empty cache"
        confirmed = sim.vehicle.arm()  # the ordinary 3 s ACK timeout, right after connect
        assert confirmed.confirmed, f"want the first command confirmed got {confirmed}"
        print(f"cold start: first HEARTBEAT after {up:.1f} s wall; progress lines: {said}")
    finally:
        assert sim.stop() == 0


#: A parent that spawns a SITL, says its pid and waits to be killed.
PARENT = """
import time
from ground.spawn import spawn_sitl
sim = spawn_sitl()
print(sim.process.pid, flush=True)
time.sleep(600)
"""
#: Wall seconds a spawned SITL may outlive its parent's SIGKILL (it stops at once).
ORPHAN_GONE_S = 30.0
#: Wall seconds for the parent to start its SITL (a first run compiles kernels).
SPAWN_WALL_S = 300.0


def _running(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.integration
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_a_spawned_sitl_stops_when_its_parent_is_killed_outright():
    """SIGKILL (a CI job's timeout, out of memory) runs no clean-up: the lifeline stops it."""
    parent = subprocess.Popen([sys.executable, "-c", PARENT], cwd=REPO, stdout=subprocess.PIPE,
                              env=dict(os.environ, PYTHONPATH=str(REPO)), text=True)  # fmt: skip
    pid = 0
    try:
        line = ""
        deadline = time.monotonic() + SPAWN_WALL_S
        while not line and parent.poll() is None and time.monotonic() < deadline:
            line = parent.stdout.readline().strip()
        assert line.isdigit(), f"want the SITL's pid from the parent got {line!r}"
        pid = int(line)
        assert _running(pid), "want the SITL running while its parent lives"
        parent.kill()
        parent.wait()
        deadline = time.monotonic() + ORPHAN_GONE_S
        while _running(pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not _running(pid), (f"want the SITL (pid {pid}) gone within {ORPHAN_GONE_S:g} s "
                                   "of its parent's SIGKILL, still running")  # fmt: skip
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait()
        if pid and _running(pid):
            os.kill(pid, signal.SIGKILL)
