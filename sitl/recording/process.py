"""The recorder's back end in a process of its own: the SITL's loop keeps only its rows.

``ProcessWriter`` has ``writer.Writer``'s interface and runs one in a child process
(``sitl.recording.child``, started as ``CHILD_BOOT``): the blocks of rows the engine writes
and the other sends go to it through a pipe, in order; the child buffers them, builds the
columns and runs rerun on another core, so the loop does not pause for the file's chunks
(issue 17). The file holds the same data as an inline recording
(``tests/sitl/test_recording_process.py``).

What the child logs (``recording off: ...``, a failed final send) comes back through a second
pipe and is logged here, on the ``sitl.recording`` logger, at the next hand-over and at close.

Ending: ``close`` hands over the rest, asks the child to finish and waits for it (at most
``CLOSE_WAIT_S``, then says so). The child runs in a process group of its own and ignores
SIGINT, SIGTERM and SIGHUP: a Ctrl-C in a terminal (or a signal to the SITL's group) reaches
the SITL, which closes the recording itself. If the
SITL is killed (SIGKILL), the child sees its pipe close and writes everything it was handed:
a hard kill loses at most the rows of the last ``HANDOFF_WALL_S`` and what still waited in the
backlog (the child starting; an inline recording: up to ``FILE_WALL_S``). If the child
dies, the recording goes off with one logged line and the run goes on; so does one whose
rerun cannot open the file (it says why and ends, ``OFF_EXIT``), and nothing more is
handed over.

Frames on both pipes: two 8-byte little-endian lengths (the pickle's, the raw part's), a
pickle (protocol 5), then the raw part. A block of rows is its pickled head (``("rows", n,
width, cmds, changes)``), then its times, wall clocks and values as little-endian float64 /
int64 / float64 bytes (``rows_frame``): pickling hundreds of Python floats and nanosecond
ints cost more than the copy. The lengths come first so that a reader can take whole frames
without unpickling them.
"""

from __future__ import annotations

import collections
import contextlib
import fcntl
import logging
import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from sitl.recording.options import RecorderConfig
from sitl.stopping import CLOSING_SIGNALS  # which the child ignores: the SITL ends it

logger = logging.getLogger("sitl.recording")

#: Wall seconds between hand-overs of the rows at most (what a SIGKILL can lose).
HANDOFF_WALL_S = 0.25
#: Wall seconds ``close`` waits for the child to write the file's end.
CLOSE_WAIT_S = 300.0
#: The child's exit code when rerun could not open the file (its logged line says why).
OFF_EXIT = 3
#: Wall seconds a child whose pipe broke has to be gone (it is ending: a bound).
ENDED_WAIT_S = 5.0
#: Pipe to the child (bytes; Linux, best effort).
PIPE_BYTES = 1 << 20
#: Frames the pipe could not take wait in memory up to this (bytes; about 26 000 rows, the
#: child's start at --speedup max), then the loop waits for the child.
BACKLOG_BYTES = 8 << 20
#: The child's command: ``CLOSING_SIGNALS`` ignored first, before any import (the rest of
#: its start-up is about 0.1 s), then ``sitl.recording.child``.
CHILD_BOOT = (
    f"import signal\nfor s in {tuple(int(s) for s in CLOSING_SIGNALS)}:\n"
    "    signal.signal(s, signal.SIG_IGN)\nimport runpy\n"
    "runpy.run_module('sitl.recording.child', run_name='__main__', alter_sys=True)\n"
)
#: A frame's header: the lengths of its pickle and of its raw part.
HEADER = struct.Struct("<QQ")
_F_SETPIPE_SZ = getattr(fcntl, "F_SETPIPE_SZ", 1031)
_HOLDING: list[tuple[int, Any]] = []  # the closing signals that came while held
_HELD = [False]  # a hold is on (the main thread's)


@contextlib.contextmanager
def closing_signals_held() -> Iterator[None]:
    """``CLOSING_SIGNALS`` held back meanwhile on the main thread: their handlers run after.

    Python runs a signal's handler on the main thread between two bytecodes, wherever the
    kernel delivered it (numpy's threads take a process-directed signal even while the main
    thread blocks it), so blocking the signal does not hold the handler back. The handlers
    are swapped for one that notes the signal; on the way out the real ones are put back and
    run for what came, in order (a default action by raising the signal again). A hold
    inside a hold adds nothing. Off the main thread nothing is held: handlers run on the
    main thread, and a close there waits for the recorder's lock.
    """
    if _HELD[0] or threading.current_thread() is not threading.main_thread():
        yield
        return
    real = {s: h for s in CLOSING_SIGNALS
            if (h := signal.getsignal(s)) is not None and h != signal.SIG_IGN}  # fmt: skip
    for s in real:
        signal.signal(s, _note)
    _HELD[0] = True
    try:
        yield
    finally:
        _HELD[0] = False
        for s, handler in real.items():
            signal.signal(s, handler)
        came, _HOLDING[:] = list(_HOLDING), []
        for signum, frame in came:
            handler = real[signal.Signals(signum)]
            if callable(handler):
                handler(signum, frame)
            else:  # SIG_DFL: the default action, now
                signal.raise_signal(signum)


def _note(signum: int, frame: Any) -> None:
    _HOLDING.append((signum, frame))


def frame(msg: Any, raw_bytes: int = 0) -> bytes:
    """One message as a frame (without the ``raw_bytes`` that follow it, if any)."""
    data = pickle.dumps(msg, protocol=5)
    return HEADER.pack(len(data), raw_bytes) + data


def rows_frame(
    n: int, t: list[float], wall: list[int], values: Any, cmds: list[Any], changes: list[Any]
) -> list[bytes]:
    """A block of rows (``StepRows.take``) as a frame, in parts (for ``os.writev``).

    Its modes are names (``StepRows``): a pickled ``Mode`` would make the child import the
    vehicle's package, and with it the plant and numba.
    """
    width = values.shape[1]
    return [frame(("rows", n, width, cmds, changes), rows_size(n, width)),
            np.asarray(t, dtype="<f8").tobytes(), np.asarray(wall, dtype="<i8").tobytes(),
            np.ascontiguousarray(values, dtype="<f8").tobytes()]  # fmt: skip


def rows_size(n: int, width: int) -> int:
    """Bytes of a block's raw part (``rows_frame``)."""
    return 8 * n * (2 + width)


def rows_block(
    n: int, width: int, raw: bytes | memoryview
) -> tuple[int, list[float], list[int], npt.NDArray[np.float64]]:
    """(n, t, wall, values) of a block's raw part, as ``Writer.add_block`` takes them."""
    t = np.frombuffer(raw, dtype="<f8", count=n)
    wall = np.frombuffer(raw, dtype="<i8", count=n, offset=8 * n)
    values = np.frombuffer(raw, dtype="<f8", offset=16 * n).reshape(n, width)
    return n, t.tolist(), wall.tolist(), values


def frames(buf: bytearray) -> Iterator[Any]:
    """The whole frames (without raw parts) at the start of ``buf`` (removed from it), decoded."""
    while len(buf) >= HEADER.size:
        size, raw = HEADER.unpack_from(buf)
        end = HEADER.size + size + raw
        if len(buf) < end:
            return
        msg = pickle.loads(buf[HEADER.size : HEADER.size + size])
        del buf[:end]
        yield msg


def child_env() -> dict[str, str]:
    """The environment of the child: this one, with this process's import path."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p or os.getcwd() for p in sys.path)
    return env


class ProcessWriter:
    """``writer.Writer``'s interface, run in a child process (see the module docstring).

    Attributes:
        closed: Nothing more is handed over (closed, or the child ended).
        due_ns: The wall clock (ns) by which the next block is handed over.
    """

    def __init__(
        self, path: Path, *, config: RecorderConfig, rec_id: str, metadata: Mapping[str, str],
        w0_ns: int,
    ) -> None:  # fmt: skip
        """Start the child and hand it the file to write (``path``, checked writable)."""
        self._path = path
        self._proc = subprocess.Popen(
            [sys.executable, "-c", CHILD_BOOT], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, env=child_env(), close_fds=True, process_group=0,
        )  # fmt: skip
        assert self._proc.stdin is not None
        assert self._proc.stdout is not None
        self._out = self._proc.stdin.fileno()
        self._in = self._proc.stdout.fileno()
        with contextlib.suppress(OSError):
            fcntl.fcntl(self._out, _F_SETPIPE_SZ, PIPE_BYTES)
        os.set_blocking(self._in, False)
        os.set_blocking(self._out, False)
        self._backlog: collections.deque[memoryview] = collections.deque()
        self._backlog_bytes = 0
        self._logs = bytearray()
        self.closed = False
        self.due_ns = time.time_ns() + int(HANDOFF_WALL_S * 1e9)
        self._write(("open", path, config, rec_id, dict(metadata), w0_ns))

    @property
    def room(self) -> int:
        """Any block: the child cuts it at its file chunks (``Writer.add_block``)."""
        return 2**31

    def open_now(self) -> None:
        """The child opens rerun as it starts: nothing to do."""

    def handing_over(self) -> contextlib.AbstractContextManager[None]:
        """Where the recorder takes a block and hands it over: the closing signals held.

        A signal between the take and the frame's write would run a close that ends the
        file without the block (up to 256 rows lost); held, its handler runs after the
        block is on the pipe.
        """
        return closing_signals_held()

    def add_block(
        self, n: int, t: list[float], wall: list[int], values: Any, cmds: list[Any],
        changes: list[Any],
    ) -> None:  # fmt: skip
        """Hand a block of rows (``StepRows.take``) to the child."""
        if self.closed or n == 0:
            return
        self._write_parts(rows_frame(n, t, wall, values, cmds, changes))
        self.due_ns = time.time_ns() + int(HANDOFF_WALL_S * 1e9)
        self._relay()

    def send(self, name: str, *args: Any, **kwargs: Any) -> None:
        """``stream.Stream.<name>(*args, **kwargs)`` in the child, in order with the rows."""
        if not self.closed:
            self._write(("send", name, args, kwargs))

    def close(self) -> None:
        """Ask the child to finish the file, and wait for it (at most ``CLOSE_WAIT_S``)."""
        if self.closed:
            return
        self._write_parts([frame(("close",))], wait=True)  # the backlog first
        self.closed = True
        with contextlib.suppress(OSError):
            self._proc.stdin.close()  # type: ignore[union-attr]  # its end of the pipe
        deadline = time.monotonic() + CLOSE_WAIT_S
        while self._proc.poll() is None and time.monotonic() < deadline:
            self._relay(wait_s=0.05)
        self._relay()
        if self._proc.poll() is None:
            logger.error("recording: the recording process did not finish %s in %.0f s; "
                         "left running", self._path, CLOSE_WAIT_S)  # fmt: skip
        elif self._proc.returncode not in (0, OFF_EXIT):  # OFF_EXIT: it said why
            logger.error("recording: the recording process ended with exit code %d; %s may "
                         "be incomplete", self._proc.returncode, self._path)  # fmt: skip
        with contextlib.suppress(OSError):
            self._proc.stdout.close()  # type: ignore[union-attr]

    def _write(self, msg: Any) -> None:
        """One message to the child (``_write_parts``)."""
        self._write_parts([frame(msg)])

    def _write_parts(self, parts: list[bytes], *, wait: bool = False) -> None:
        """One frame to the child, whole and in order; the closing signals held meanwhile.

        What a full pipe does not take waits in the backlog (the child is starting, or
        busy), sent first at the next write; the loop waits only when the backlog holds
        ``BACKLOG_BYTES`` or ``wait`` (close).
        """
        with closing_signals_held():
            try:
                size = sum(map(len, parts))
                sent = 0
                if not self._backlog:
                    with contextlib.suppress(BlockingIOError):
                        sent = os.writev(self._out, parts)
                if sent < size:
                    self._backlog.append(memoryview(b"".join(parts))[sent:])
                    self._backlog_bytes += size - sent
                self._pump(wait=wait or self._backlog_bytes > BACKLOG_BYTES)
            except OSError as e:  # the child ended: the run goes on without the recording
                self.closed = True
                self._backlog.clear()
                with contextlib.suppress(subprocess.TimeoutExpired):
                    self._proc.wait(ENDED_WAIT_S)
                code = self._proc.poll()
                self._relay()
                if code != OFF_EXIT:  # OFF_EXIT: its relayed line said why
                    logger.error("recording off: the recording process ended (%s); %s keeps what "
                                 "it was handed", e if code is None else f"exit code {code}",
                                 self._path)  # fmt: skip

    def _pump(self, *, wait: bool) -> None:
        """Send the backlog, as much as the pipe takes (all of it if ``wait``)."""
        backlog = self._backlog
        while backlog:
            try:
                n = os.write(self._out, backlog[0])
            except BlockingIOError:
                if not wait:
                    return
                if not select.select([], [self._out], [], CLOSE_WAIT_S)[1]:
                    raise OSError(f"it took nothing for {CLOSE_WAIT_S:.0f} s") from None
                continue
            self._backlog_bytes -= n
            if n == len(backlog[0]):
                backlog.popleft()
            else:
                backlog[0] = backlog[0][n:]

    def _relay(self, *, wait_s: float = 0.0) -> None:
        """Log what the child logged (a frame: logger name, level, message)."""
        if wait_s:
            select.select([self._in], [], [], wait_s)
        with contextlib.suppress(BlockingIOError, OSError):
            while chunk := os.read(self._in, 65536):
                self._logs += chunk
        for name, level, text in frames(self._logs):
            logging.getLogger(name).log(level, "%s", text)
