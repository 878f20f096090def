"""Interop harness: the SITL and a third-party client, each a separate process, on loopback.

The client binds ``udpin:127.0.0.1:PORT`` (a free ephemeral port) and the SITL sends to it
with ``--out udpout:127.0.0.1:PORT``, which is how people run ArduPilot SITL with MAVProxy /
MAVSDK. Every process gets a hard wall-time bound and is terminated on teardown; on failure
the assertion message carries the tail of both processes' output.
"""

from __future__ import annotations

import contextlib
import importlib.util
import json
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import pytest

REPO = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
SURVEY = REPO / "ground" / "data" / "survey.waypoints"
#: Home at the survey file's home (its item 0), heading 30 deg so heading checks are not 0 = 0.
HOME = "41.524,-70.671,0,30"
HOME_HEADING_DEG = 30.0
#: Wall seconds from process start to "sysid N on ..." (imports numba, rerun, pymavlink; the
#: kernels compile after this, before the first HEARTBEAT). Sized for a machine 5x slower.
SITL_READY_S = 120.0
#: Wall seconds for the warm-up run: a cold compile is ~5 s on the reference machine, ~25 s
#: when it is loaded; minutes on a slow one, and more once the autopilot is compiled too.
WARM_S = 600.0
STOP_WAIT_S = 5.0  # wall: SIGTERM -> exit, then SIGKILL
TAIL_LINES = 40


def free_udp_port() -> int:
    """A free loopback UDP port (bound and released; the client binds it right after)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def require(module: str) -> None:
    """Skip when a client package is missing (it is in the ``test`` extra)."""
    if importlib.util.find_spec(module) is None:
        pytest.skip(f"{module} not installed (pip install '.[test]')")


def client_env(home: Path | None = None) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env["PYTHONUNBUFFERED"] = "1"
    if home is not None:  # MAVProxy reads ~/.mavproxy/mavinit.scr: keep the user's out of it
        env["HOME"] = str(home)
    return env


@dataclass
class Proc:
    """A child process whose merged output is read line by line (timestamped, wall)."""

    name: str
    popen: subprocess.Popen[str]
    prompt: re.Pattern[str] | None = None  # stripped from line starts (MAVProxy's "MODE> ")
    lines: list[tuple[float, str]] = field(default_factory=list)

    @classmethod
    def start(
        cls, name: str, argv: list[str], *, env: dict[str, str], cwd: Path, prompt: str = ""
    ) -> Proc:
        popen = subprocess.Popen(
            argv, cwd=cwd, env=env, text=True, bufsize=1, errors="replace",
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            start_new_session=True,
        )  # fmt: skip
        proc = cls(name, popen, re.compile(prompt) if prompt else None)
        threading.Thread(target=proc._read, args=(popen.stdout,), daemon=True).start()
        return proc

    def _read(self, stream: IO[str]) -> None:
        for line in stream:
            text = line.rstrip("\n")
            if self.prompt is not None:
                text = self.prompt.sub("", text)
            item = (time.monotonic(), text)
            self.lines.append(item)

    def send(self, text: str) -> None:
        """One line on the child's stdin (MAVProxy commands)."""
        assert self.popen.stdin is not None
        self.popen.stdin.write(text + "\n")
        self.popen.stdin.flush()

    def mark(self) -> int:
        """Index of the next output line (for ``expect(..., since=mark)``)."""
        return len(self.lines)

    def expect(self, pattern: str, *, timeout: float, since: int = 0) -> re.Match[str]:
        """First output line at index >= ``since`` matching ``pattern`` within ``timeout`` s."""
        rx = re.compile(pattern)
        deadline = time.monotonic() + timeout
        i = since
        while True:
            while i < len(self.lines):
                m = rx.search(self.lines[i][1])
                if m:
                    return m
                i += 1
            left = deadline - time.monotonic()
            if left <= 0 or (self.popen.poll() is not None and i >= len(self.lines)):
                break
            time.sleep(min(0.02, left))
        raise AssertionError(
            f"want {self.name} output matching {pattern!r} within {timeout} s, got:\n"
            + self.tail(since)
        )

    def settle(self, *, quiet_s: float, timeout: float) -> None:
        """Wait until no new output line for ``quiet_s`` (or ``timeout`` passes)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            last = self.lines[-1][0] if self.lines else 0.0
            if time.monotonic() - last >= quiet_s:
                return
            time.sleep(0.05)

    def find(self, pattern: str, *, since: int = 0) -> re.Match[str] | None:
        rx = re.compile(pattern)
        for _, line in self.lines[since:]:
            if m := rx.search(line):
                return m
        return None

    def time_of(self, pattern: str) -> float | None:
        rx = re.compile(pattern)
        return next((t for t, line in self.lines if rx.search(line)), None)

    def text(self, since: int = 0) -> str:
        return "\n".join(line for _, line in self.lines[since:])

    def tail(self, since: int = 0) -> str:
        return "\n".join(f"  {self.name}| {ln}" for _, ln in self.lines[since:][-TAIL_LINES:])

    def stop(self) -> int | None:
        """SIGTERM the process group, SIGKILL after STOP_WAIT_S; returns the exit code."""
        if self.popen.poll() is None:
            try:
                os.killpg(self.popen.pid, signal.SIGTERM)
                self.popen.wait(STOP_WAIT_S)
            except (ProcessLookupError, subprocess.TimeoutExpired):
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(self.popen.pid, signal.SIGKILL)
                self.popen.wait(STOP_WAIT_S)
        if self.popen.stdin is not None:
            with contextlib.suppress(OSError):
                self.popen.stdin.close()
        return self.popen.returncode


def start_sitl(
    port: int, *, speedup: float, cwd: Path, extra: Sequence[str] = ("--no-params",)
) -> Proc:
    """``python -m sitl`` sending to a client on ``port``; returns once it says it is up.

    ``extra``: further arguments (default: keep no parameters between runs).
    """
    argv = [sys.executable, "-m", "sitl", "--speedup", f"{speedup:g}", "--home", HOME,
            "--out", f"udpout:127.0.0.1:{port}", "--no-record", *extra]  # fmt: skip
    proc = Proc.start("sitl", argv, env=client_env(), cwd=cwd)
    proc.expect(r"sysid \d+ on udpout", timeout=SITL_READY_S)
    return proc


@pytest.fixture(scope="session")
def sitl_warm(tmp_path_factory: pytest.TempPathFactory) -> None:
    """Run the SITL once for a moment so numba's on-disk cache holds the compiled kernels.

    The SITL compiles (or loads) its kernels before its first HEARTBEAT; cold, that takes
    seconds to minutes, which the clients' own connect windows (MAVProxy's, MAVSDK's) are not
    sized for. Cached, a start takes about a second.
    """
    argv = [sys.executable, "-m", "sitl", "--speedup", "max", "--duration", "0.5", "--no-record",
            "--no-params", "--out", f"udpout:127.0.0.1:{free_udp_port()}"]  # fmt: skip
    done = subprocess.run(argv, env=client_env(), cwd=tmp_path_factory.mktemp("warm"),
                          capture_output=True, text=True, timeout=WARM_S, check=False)  # fmt: skip
    assert done.returncode == 0, f"want the SITL to run 0.5 s and exit 0, got:\n{done.stderr}"


@pytest.fixture(scope="module")
def module_tmp(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("interop")


@pytest.fixture(scope="module")
def sitl_factory(module_tmp: Path, sitl_warm: None) -> Iterator[Any]:
    """``sitl_factory(port, speedup=...)`` -> a running SITL, stopped at module teardown."""
    procs: list[Proc] = []

    def make(port: int, *, speedup: float = 1.0, extra: Sequence[str] = ("--no-params",)) -> Proc:
        proc = start_sitl(port, speedup=speedup, cwd=module_tmp, extra=extra)
        procs.append(proc)
        return proc

    yield make
    for proc in procs:
        proc.stop()


@dataclass(frozen=True, slots=True)
class JsonRun:
    """Steps printed by a JSON-lines client script, by step name, plus both logs."""

    steps: dict[str, dict[str, Any]]
    log: str

    def step(self, name: str) -> dict[str, Any]:
        got = self.steps.get(name)
        assert got is not None, f"want step {name!r} reported by the client, got:\n{self.log}"
        assert "error" not in got, f"step {name!r} failed in the client: {got['error']}\n{self.log}"
        return got


def run_json_client(script: str, args: list[str], *, sitl: Proc, timeout: float) -> JsonRun:
    """Run ``tests/interop/SCRIPT`` (a client process) to completion within ``timeout`` s."""
    argv = [sys.executable, str(HERE / script), *args]
    try:
        done = subprocess.run(argv, env=client_env(), cwd=HERE, capture_output=True, text=True,
                              timeout=timeout, check=False)  # fmt: skip
        out, err, rc = done.stdout, done.stderr, done.returncode
    except subprocess.TimeoutExpired as exc:
        out = exc.stdout.decode() if isinstance(exc.stdout, bytes) else exc.stdout or ""
        err = exc.stderr.decode() if isinstance(exc.stderr, bytes) else exc.stderr or ""
        rc = f"timed out after {timeout} s"
    steps: dict[str, dict[str, Any]] = {}
    for line in out.splitlines():
        try:
            item = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(item, dict) and "step" in item:
            steps[item.pop("step")] = item
    log = (f"{script} exit {rc}\n--- stdout\n{out[-6000:]}\n--- stderr\n{err[-3000:]}\n"
           f"--- sitl\n{sitl.tail()}")  # fmt: skip
    return JsonRun(steps, log)
