"""Shared helpers of the SITL benchmarks: spawn ``remus-sitl``, drain or read its telemetry.

Not a benchmark itself (``python benchmarks/NAME.py`` for those). Everything binds 127.0.0.1
ephemeral ports; processes are terminated by their own handle.
"""

from __future__ import annotations

import json
import math
import os
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:  # this checkout's packages, whatever is installed
    sys.path.insert(0, str(REPO))
CLK_TCK = os.sysconf("SC_CLK_TCK")
SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)  # Linux

#: Arm, GUIDED, 1500 rpm, 5 m depth, heading 90 deg: the autopilot runs every step.
FLY_SCRIPT: list[dict[str, Any]] = [
    {"t": 0.1, "type": "COMMAND_LONG", "command": 400, "param1": 1},
    {"t": 0.2, "type": "COMMAND_LONG", "command": 176, "param1": 1, "param2": 4},
    {"t": 0.3, "type": "COMMAND_LONG", "command": 178, "param1": 1, "param2": -1, "param3": 25},
    {"t": 0.4, "type": "SET_POSITION_TARGET_GLOBAL_INT", "coordinate_frame": 6,
     "type_mask": 0x0DFB, "alt": -5.0},
    {"t": 0.5, "type": "COMMAND_LONG", "command": 115, "param1": 90},
]  # fmt: skip


def fly_script(directory: str) -> str:
    """Write ``FLY_SCRIPT`` to a file in ``directory``; returns its path."""
    path = Path(directory) / "fly.json"
    path.write_text(json.dumps(FLY_SCRIPT), encoding="utf-8")
    return str(path)


def cpu_seconds(pid: int) -> float:
    """utime + stime of a process (s), from /proc/<pid>/stat."""
    with open(f"/proc/{pid}/stat", encoding="ascii") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK


def percentile(values: Sequence[float], q: float) -> float:
    """The q-quantile (0..1) of values, nearest rank."""
    s = sorted(values)
    return s[min(len(s) - 1, max(0, math.ceil(q * len(s)) - 1))] if s else math.nan


def _stamp(ancillary: list[tuple[int, int, bytes]]) -> float:
    """The SO_TIMESTAMPNS time (s) of a received datagram, else now."""
    for level, kind, data in ancillary:
        if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS and len(data) >= 16:
            sec, nsec = struct.unpack("qq", data[:16])
            return sec + nsec * 1e-9
    return time.time()


@dataclass
class Client:
    """A loopback UDP client: the SITL's ``--out udpout`` target.

    A thread receives every datagram, parses it and calls ``on_message(msg, arrival)``, with
    arrival the kernel's receive time stamp of the datagram (``SO_TIMESTAMPNS``, in the
    ``time.time()`` clock, s): the moment it reached the client's socket, free of the client
    thread's own scheduling delay on a busy machine. ``send`` answers the vehicle at the
    address it sends from.
    """

    on_message: Callable[[Any, float], None] | None = None
    count: int = 0
    sock: socket.socket = field(init=False)
    vehicle: tuple[str, int] | None = field(init=False, default=None)

    def __post_init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
        self.sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self.mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
        self._parser = mavlink.MAVLink(None)
        self._parser.robust_parsing = True
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    @property
    def url(self) -> str:
        """The ``--out`` URL for the SITL."""
        return f"udpout:127.0.0.1:{self.sock.getsockname()[1]}"

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                data, anc, _flags, addr = self.sock.recvmsg(65535, 64)
            except TimeoutError:
                continue
            except OSError:
                return
            now = _stamp(anc)
            self.vehicle = addr
            self.count += 1
            if self.on_message is not None:
                for m in self._parser.parse_buffer(data) or []:
                    self.on_message(m, now)

    def send(self, msg: Any) -> None:
        """Send one message to the vehicle (after its first datagram arrived)."""
        if self.vehicle is None:
            raise RuntimeError("no datagram from the vehicle yet")
        self.sock.sendto(msg.pack(self.mav), self.vehicle)

    def wait_vehicle(self, timeout_s: float = 10.0) -> None:
        """Block until the vehicle has sent something."""
        end = time.monotonic() + timeout_s
        while self.vehicle is None:
            if time.monotonic() > end:
                raise TimeoutError("no datagram from the SITL")
            time.sleep(0.01)

    def close(self) -> None:
        """Stop the thread and close the socket."""
        self._stop.set()
        self._thread.join()
        self.sock.close()


def spawn(*args: str, stderr: Any = subprocess.DEVNULL) -> subprocess.Popen[str]:
    """Start ``python -m sitl ARGS`` from the repository."""
    return subprocess.Popen(
        [sys.executable, "-m", "sitl", "--no-params", *args], cwd=REPO, stderr=stderr,
        stdout=subprocess.DEVNULL,
        env=dict(os.environ, PYTHONPATH=str(REPO)), text=True,
    )  # fmt: skip


def stop(proc: subprocess.Popen[str]) -> None:
    """SIGTERM one process we started and reap it."""
    if proc.poll() is None:
        proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def temp_dir() -> tempfile.TemporaryDirectory[str]:
    """A scratch directory for recordings and scripts."""
    return tempfile.TemporaryDirectory(prefix="remus-bench-")
