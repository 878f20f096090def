"""Live view: the recording also streams to a rerun viewer while the ``.rrd`` file is written.

``--view`` starts a local viewer bound to 127.0.0.1 (``rerun --bind 127.0.0.1``; ``rr.spawn``
would bind every interface) and streams to it; ``--connect URL`` streams to a viewer or
``rerun --serve-grpc`` proxy that is already running. The viewer outlives the SITL.

The live stream is a second rerun stream (same application and recording id, so the viewer
shows one recording) fed by a worker thread through a bounded queue: rerun's gRPC client holds
everything in memory while it cannot connect and then *blocks the logging thread* (measured
with rerun-sdk 0.41.0), so it must never sit on the simulation's thread. After each batch the
worker waits for delivery (``flush`` with a timeout): a viewer that never answers within
``CONNECT_GRACE_S``, closes, or falls ``QUEUE_BATCHES`` batches behind turns the live view off
with one log line; the file is written by its own stream and is never affected.
"""

from __future__ import annotations

import logging
import os
import queue
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import rerun as rr

from sitl.recording.target import LOOPBACK, RERUN_QUIET_LOG, LiveTarget
from sitl.stopping import CLOSING_SIGNALS

logger = logging.getLogger("sitl.recording")

#: Wall seconds a viewer gets to accept the stream (a spawned viewer starts in 1-3 s on a
#: laptop; software-rendered or loaded machines take longer).
CONNECT_GRACE_S = 30.0
#: Wall seconds the worker waits for one batch to reach the viewer.
FLUSH_WAIT_S = 5.0
#: Batches (about one per wall second) held for a slow viewer before the live view is dropped.
QUEUE_BATCHES = 120
#: Wall seconds ``close`` gives the worker to deliver what is queued (the file is already
#: complete by then; ``remus-ground``'s spawn gives a stopping SITL 10 s).
CLOSE_WAIT_S = 5.0
#: Wall seconds ``close`` waits for a stream still connecting (a viewer on this machine or
#: the network connects in milliseconds; rerun blocks 5 s on one nobody listens at).
CONNECTING_WAIT_S = 1.0
_ANSI = re.compile(r"\x1b\[[0-9;]*m")
#: Runs a command with the signals this process ignores back at their defaults (``python -I
#: -S -c _DEFAULT_SIGNALS CMD ARGS``): an ignored signal stays ignored across ``exec``. SIGPIPE and
#: SIGXFSZ too, which Python ignores itself (``subprocess``'s ``restore_signals``).
_DEFAULT_SIGNALS = (
    "import os, signal, sys\n"
    f"for s in {tuple(int(s) for s in CLOSING_SIGNALS)} + (signal.SIGPIPE, signal.SIGXFSZ):\n"
    "    signal.signal(s, signal.SIG_DFL)\n"
    "os.execvp(sys.argv[1], sys.argv[1:])\n"
)


def find_viewer() -> str | None:
    """The ``rerun`` viewer: on PATH, else beside this Python (a venv that is not activated)."""
    found = shutil.which("rerun")
    if found:
        return found
    beside = Path(sys.executable).parent / "rerun"
    return str(beside) if beside.is_file() and os.access(beside, os.X_OK) else None


def viewer_command(executable: str, port: int) -> list[str]:
    """The command line of a local viewer that listens on 127.0.0.1 only."""
    return [executable, "--port", str(port), "--bind", LOOPBACK, "--expect-data-soon"]


def _port(url: str) -> int:
    return int(url.rsplit(":", 1)[1].split("/", 1)[0])


@dataclass(frozen=True, slots=True)
class Viewer:
    """A viewer the SITL started: its process and the file its output goes to."""

    process: subprocess.Popen[bytes]
    log_path: Path

    def exit_reason(self) -> str | None:
        """None while it runs; else its exit code and the last line it printed."""
        code = self.process.poll()
        if code is None:
            return None
        try:
            lines = self.log_path.read_text(errors="replace").strip().splitlines()
        except OSError:
            lines = []
        last = _ANSI.sub("", lines[-1]).strip() if lines else "no output"
        return f"code {code}: {last[-200:]}"


def spawn_viewer(target: LiveTarget) -> Viewer | None:
    """Start the local viewer of ``--view`` in its own session (it outlives the SITL).

    From a process that ignores the closing signals (the recording process) it starts with
    them at their defaults, so that a ``kill`` or Ctrl-C in its own terminal still ends it.

    Returns:
        The viewer, or None (logged once) when there is no viewer executable.
    """
    exe = target.viewer or find_viewer()
    if exe is None or shutil.which(exe) is None:
        logger.warning(
            "live view off: no rerun viewer found (%s); install rerun-sdk or put its `rerun` "
            "on PATH. The recording is still written to the file",
            exe or "`rerun` not on PATH",
        )
        return None
    # The viewer logs to a file of its own (a pipe could fill up and stall it); rerun's quiet
    # setting of this process is not passed on, the viewer's own messages go there.
    env = {k: v for k, v in os.environ.items() if k != "RUST_LOG" or v != RERUN_QUIET_LOG}
    env["RERUN_APP_ONLY"] = "true"  # as rr.spawn: skip the analytics prompt
    fd, log_name = tempfile.mkstemp(prefix="remus-viewer-", suffix=".log")
    try:
        proc = subprocess.Popen(
            _with_default_signals(viewer_command(exe, _port(target.url))),
            stdin=subprocess.DEVNULL,
            stdout=fd,
            stderr=subprocess.STDOUT,
            env=env,
            start_new_session=True,
        )
    except OSError as e:
        logger.warning("live view off: cannot start %s: %s", exe, e.strerror or e)
        return None
    finally:
        os.close(fd)
    logger.info("live view: started the rerun viewer (pid %d, log %s)", proc.pid, log_name)
    return Viewer(process=proc, log_path=Path(log_name))


def _with_default_signals(command: list[str]) -> list[str]:
    """``command``, through ``_DEFAULT_SIGNALS`` where this process ignores a closing signal."""
    if all(signal.getsignal(s) is not signal.SIG_IGN for s in CLOSING_SIGNALS):
        return command
    return [sys.executable, "-I", "-S", "-c", _DEFAULT_SIGNALS, *command]


class LiveStream:
    """The worker thread that forwards recorded chunks to a viewer (never blocks the caller).

    Args:
        target: Where to stream.
        ids: (application id, recording id) of the file's stream, so the viewer shows one
            recording.
        setup: Called with the live stream before any chunk: blueprint and static content.
    """

    def __init__(
        self, target: LiveTarget, *, ids: tuple[str, str], setup: Callable[[Any], None]
    ) -> None:
        self.target = target
        self._ids, self._setup = ids, setup
        self._queue: queue.Queue[list[Any] | None] = queue.Queue(maxsize=QUEUE_BATCHES)
        self._lost: str | None = None
        self._connected = False
        #: Set once the stream is connected to its sink and has sent the setup; ``_tried``:
        #: a delivery was waited for (``_check``), whatever came of it.
        self._ready = threading.Event()
        self._tried = False
        self._viewer = spawn_viewer(target) if target.spawn else None
        self._thread = threading.Thread(target=self._run, name="rerun-live", daemon=True)
        if target.spawn and self._viewer is None:
            self._lost = "no viewer"
            return
        self._t0 = time.monotonic()
        self._thread.start()
        logger.info("live view: streaming to %s", target.url)

    @property
    def is_live(self) -> bool:
        """Whether chunks are still forwarded (False once the live view was turned off)."""
        return self._lost is None

    def put(self, chunks: list[Any]) -> None:
        """Queue one batch of chunks for the viewer; drops the live view if it fell behind."""
        if self._lost is not None or not chunks:
            return
        try:
            self._queue.put_nowait(chunks)
        except queue.Full:
            self._lose(f"the viewer at {self.target.url} fell {QUEUE_BATCHES} batches behind")

    def close(self, timeout_s: float = CLOSE_WAIT_S) -> None:
        """Deliver what is queued (bounded wait), then disconnect; idempotent.

        A viewer that never accepted the stream is not waited for: one that did not take a
        delivery, or that the stream could not reach within ``CONNECTING_WAIT_S``. The run
        then ends at once, and rerun makes one last connection attempt at exit (at most about
        5 s). A stream that reached its viewer but has not delivered yet (a run shorter than
        the recording's start, as with a recording process) delivers what is queued, and so
        does one to the viewer the SITL started while it is still starting.
        """
        if not self._thread.is_alive():
            return
        starting = self._viewer is not None and self._viewer.exit_reason() is None
        if not (self._connected or starting) and (
            self._tried or not self._ready.wait(CONNECTING_WAIT_S)
        ):
            self._lose(f"no viewer accepted the stream at {self.target.url}")
            return
        try:
            self._queue.put(None, timeout=timeout_s)
        except queue.Full:
            self._lose("the viewer did not take the last data")
            return
        self._thread.join(timeout_s)
        if self._thread.is_alive():
            self._lose(f"the viewer did not take the last data within {timeout_s:g} s")
        elif not self._connected:
            self._lose(f"no viewer accepted the stream at {self.target.url}")

    def _lose(self, reason: str) -> None:
        if self._lost is None:
            self._lost = reason
            logger.warning("live view off: %s; the recording continues in the file", reason)

    def _run(self) -> None:
        app, rec_id = self._ids
        try:
            rec = rr.RecordingStream(app, recording_id=rec_id)
            rec.set_log_time_enabled(False)
            rec.set_sinks(rr.GrpcSink(self.target.url))  # unreachable: blocks ~5 s (here only)
            self._setup(rec)
            self._ready.set()
            while self._lost is None and (item := self._queue.get()) is not None:
                rec.send_chunks(item)
                self._check(rec)
            if self._lost is None and not self._connected:
                self._check(rec)  # closed before any batch: whether the setup arrived
            rec.disconnect()  # never reached: rerun tries once more (<= 5 s), then drops
        except Exception as e:  # rerun raises plain exceptions; the file must not care
            self._lose(f"the live stream failed ({type(e).__name__}: {e})")

    def _check(self, rec: Any) -> None:
        """Wait for the batch to be delivered; turn the live view off if it cannot be."""
        try:
            rec.flush(timeout_sec=FLUSH_WAIT_S)
            self._connected = True
            return
        except RuntimeError as e:
            why = str(e)
        finally:
            self._tried = True
        viewer = self._viewer
        reason = viewer.exit_reason() if viewer is not None and not self._connected else None
        if reason is not None and not reason.startswith("code 0"):  # 0: another viewer took it
            self._lose(f"the rerun viewer exited ({reason})")
        elif "severed" in why:
            self._lose(f"the viewer at {self.target.url} went away")
        elif not self._connected and time.monotonic() - self._t0 > CONNECT_GRACE_S:
            self._lose(
                f"no viewer accepted the stream at {self.target.url} within {CONNECT_GRACE_S:g} s"
            )
