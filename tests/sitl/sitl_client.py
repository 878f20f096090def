"""A tiny pymavlink test client for the SITL process (loopback, ephemeral ports, sim-time waits)."""

from __future__ import annotations

import contextlib
import math
import os
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from pymavlink import mavutil

REPO = Path(__file__).resolve().parents[2]
#: Wall-time bound on any single wait (s).
WALL_TIMEOUT_S = 30.0
#: Most messages one ``Vehicle.drain`` reads (a default 208 kB socket buffer holds ~4000).
DRAIN_MAX = 4000


def startup_error(*args: str, cwd: Path, record: Path | None = None) -> str:
    """The one-line start-up error of ``python -m sitl ARGS`` (which must exit 1, no traceback).

    ``record``: the recording file to give (default ``--no-record``).
    """
    rec = ["--record", str(record)] if record is not None else ["--no-record"]
    done = subprocess.run(
        [sys.executable, "-m", "sitl", *rec, "--duration", "0", *args,
         "--out", "udpout:127.0.0.1:9"],
        cwd=cwd, env=dict(os.environ, PYTHONPATH=str(REPO)), capture_output=True, text=True,
        timeout=60,
    )  # fmt: skip
    assert done.returncode == 1, done.stderr
    assert "Traceback" not in done.stderr
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("remus-sitl: error:"), done.stderr
    return last


def stop_process(proc: subprocess.Popen[bytes]) -> None:
    """SIGTERM a SITL (it exits within 2 s), then SIGKILL if it did not; always reaped."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    if proc.stdin is not None:
        proc.stdin.close()


class Vehicle:
    """A running ``python -m sitl`` and a pymavlink connection it sends to."""

    def __init__(self, *extra: str, speedup: str = "20") -> None:
        self.conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=255,
                                               source_component=190)  # fmt: skip
        port = self.conn.port.getsockname()[1]
        # no parameter file unless the test names one (in its tmp dir)
        params = () if "--params" in extra else ("--no-params",)
        env = dict(os.environ, PYTHONPATH=str(REPO))
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "sitl", "--no-record", *params, "--speedup", speedup,
             "--out", f"udpout:127.0.0.1:{port}", "--lifeline", *extra],
            cwd=REPO, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )  # fmt: skip  # --lifeline: a killed test run leaves no SITL running
        self.t = 0.0  # latest simulated time seen (s)
        self.texts: list[str] = []

    # ----------------------------------------------------------------- receiving
    def recv(self, timeout: float = 0.5) -> Any:
        return self._note(self.conn.recv_match(blocking=True, timeout=timeout))

    def _note(self, msg: Any) -> Any:
        if msg is None:
            return None
        if msg.get_type() == "BAD_DATA":
            return None
        tb = getattr(msg, "time_boot_ms", None)
        if tb is not None and msg.get_type() != "SET_POSITION_TARGET_GLOBAL_INT":
            self.t = max(self.t, tb / 1000.0)
        if msg.get_type() == "STATUSTEXT":
            if msg.id and msg.chunk_seq > 0 and self.texts:
                self.texts[-1] += msg.text
                msg.text = self.texts[-1]
            else:
                self.texts.append(msg.text)
        return msg

    def wait(self, kind: str, cond: Callable[[Any], bool] = lambda m: True, *,
             sim_s: float = 60.0) -> Any:  # fmt: skip
        """First message of a type satisfying cond within sim_s simulated seconds."""
        t_end, wall_end = self.t + sim_s, time.monotonic() + WALL_TIMEOUT_S
        while self.t <= t_end and time.monotonic() < wall_end:
            msg = self.recv()
            if msg is not None and msg.get_type() == kind and cond(msg):
                return msg
            if self.proc.poll() is not None:
                raise AssertionError(f"sitl exited: {self.proc.stderr.read().decode()[-2000:]}")
        return None

    def heartbeat(self) -> Any:
        msg = self.wait("HEARTBEAT", sim_s=30.0)
        assert msg is not None, "no HEARTBEAT"
        self.conn.target_system, self.conn.target_component = msg.get_srcSystem(), 0
        return msg

    def sample(self, kind: str, sim_s: float) -> list[Any]:
        """Every message of a type over the next sim_s simulated seconds."""
        out, t_end, wall_end = [], self.t + sim_s, time.monotonic() + WALL_TIMEOUT_S
        while self.t < t_end and time.monotonic() < wall_end:
            msg = self.recv()
            if msg is not None and msg.get_type() == kind:
                out.append(msg)
        return out

    # ----------------------------------------------------------------- sending
    @property
    def mav(self) -> Any:
        return self.conn.mav

    def drain(self) -> None:
        """Read what is already queued (the client falls behind a fast SITL), so that a reply
        to what is sent next is not read only after seconds of old telemetry.

        At most ``DRAIN_MAX`` messages (about a full socket buffer): a SITL that sends faster
        than pymavlink parses (``--speedup max`` with the default streams) never leaves the
        queue empty, and a test then fails in its next wait rather than hanging here.
        """
        for _ in range(DRAIN_MAX):
            msg = self.conn.recv_match(blocking=False)
            if msg is None:
                return
            self._note(msg)

    def command(self, command: int, *params: float, component: int = 0) -> int | None:
        """COMMAND_LONG; returns the ACK result (None if no ACK)."""
        self.drain()
        p = list(params) + [0.0] * (7 - len(params))
        self.mav.command_long_send(self.conn.target_system, component, command, 0, *p)
        ack = self.wait("COMMAND_ACK", lambda m: m.command == command, sim_s=5.0)
        return None if ack is None else ack.result

    def set_mode(self, number: int) -> int | None:
        return self.command(176, 1, number)

    def arm(self) -> int | None:
        return self.command(400, 1)

    def depth(self, depth_m: float, mask: int = 0x0DFB) -> None:
        self.mav.set_position_target_global_int_send(
            0, self.conn.target_system, 1, 6, mask, 0, 0, -depth_m, 0, 0, 0, 0, 0, 0, 0, 0
        )

    def statustext_containing(self, needle: str, sim_s: float = 5.0) -> str | None:
        found = [t for t in self.texts if needle in t]
        if found:
            return found[0]
        msg = self.wait("STATUSTEXT", lambda m: needle in m.text, sim_s=sim_s)
        return None if msg is None else msg.text

    def close(self) -> int:
        stop_process(self.proc)
        self.conn.close()
        return self.proc.returncode


@contextlib.contextmanager
def vehicle(*extra: str, speedup: str = "20") -> Iterator[Vehicle]:
    v = Vehicle(*extra, speedup=speedup)
    try:
        yield v
    finally:
        v.close()


def deg(rad: float) -> float:
    return math.degrees(rad)


def ang_err_deg(a_deg: float, b_deg: float) -> float:
    return (a_deg - b_deg + 180.0) % 360.0 - 180.0
