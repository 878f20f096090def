"""The recording process (started by ``process`` with ``process.CHILD_BOOT``).

Reads frames from its standard input (``process.frame``, ``process.rows_frame``):
``("open", path, config, rec_id, metadata, w0_ns)`` first, then blocks of rows and
``("send", name, args, kwargs)`` in the order the SITL made them, until ``("close",)`` or the
end of the pipe (the SITL was killed); then it writes what it holds and the file's end. Its
log records go back as frames on its standard output; anything else printed goes to
standard error. If rerun cannot open the file, it says why in one logged line and ends at
once with ``process.OFF_EXIT``: the SITL then stops handing it rows.

A thread reads the pipe from the start, before the writer and rerun load (about a second on
a slow machine), so that a SITL at ``--speedup max`` does not wait on a full pipe meanwhile.
"""

from __future__ import annotations

import logging
import os
import pickle
import queue
import signal
import sys
import threading
from pathlib import Path
from typing import Any, BinaryIO

from sitl.recording.process import HEADER, OFF_EXIT, frame, rows_block
from sitl.stopping import CLOSING_SIGNALS


class _Relay(logging.Handler):
    """Log records as frames to the SITL (``process.ProcessWriter._relay`` logs them)."""

    def __init__(self, fd: int) -> None:
        super().__init__()
        self.fd = fd

    def emit(self, record: logging.LogRecord) -> None:
        text = record.getMessage()
        if record.exc_info:
            text += "\n" + logging.Formatter().formatException(record.exc_info)
        data = memoryview(frame((record.name, record.levelno, text)))
        try:
            while data:
                data = data[os.write(self.fd, data) :]
        except OSError:
            self.handleError(record)


def read(inp: BinaryIO) -> tuple[bytes, bytes] | None:
    """The next frame, (pickle, raw part), not decoded; None at the end of the pipe.

    A frame cut short counts as the end. Nothing is unpickled here: the reader thread must
    not import what a pickle names while the main thread imports it too.
    """
    head = inp.read(HEADER.size)
    if len(head) < HEADER.size:
        return None
    size, raw_size = HEADER.unpack(head)
    data, raw = inp.read(size), inp.read(raw_size) if raw_size else b""
    if len(data) < size or len(raw) < raw_size:
        return None
    return data, raw


def decode(data: bytes, raw: bytes) -> Any:
    """A frame's message (a block of rows with its raw part appended)."""
    msg = pickle.loads(data)
    return (*msg, raw) if msg[0] == "rows" else msg


def _reader(inp: BinaryIO, out: queue.SimpleQueue[Any]) -> None:
    while (got := read(inp)) is not None:
        out.put(got)
    out.put(None)


#: Put in the queue of frames when rerun could not open the file (``serve`` ends).
_OFF = (b"", b"")


def serve(messages: queue.SimpleQueue[Any]) -> int:
    """Write the recording the frames in ``messages`` describe; the exit code.

    ``OFF_EXIT`` as soon as rerun could not open the file (it said why).
    """
    from sitl.recording.writer import SENDS, Writer  # the columns, then rerun (on a thread)

    writer: Writer | None = None
    try:
        while (got := messages.get()) is not None:
            if got is _OFF:
                return OFF_EXIT
            msg = decode(*got)
            kind = msg[0]
            if kind == "close":
                break
            if kind == "open":
                _, path, config, rec_id, metadata, w0_ns = msg
                writer = Writer(Path(path), config=config, rec_id=rec_id, metadata=metadata,
                                w0_ns=w0_ns)  # fmt: skip
                writer.open_soon(on_fail=lambda: messages.put(_OFF))
            elif writer is None:
                raise ValueError(f"recording process: {kind!r} before 'open'")
            elif kind == "rows":
                _, n, width, cmds, changes, raw = msg
                writer.add_block(*rows_block(n, width, raw), cmds, changes)
            elif kind == "send" and msg[1] in SENDS:
                writer.send(msg[1], *msg[2], **msg[3])
            else:
                raise ValueError(f"recording process: unknown message {kind!r}")
    finally:
        if writer is not None:
            writer.close()
    return 0


def main() -> int:
    """The process: the pipes set up, signals ignored (the SITL ends the recording).

    ``SIG_IGN`` (``process.CHILD_BOOT`` set it before any import; again here for a child run
    otherwise), not a handler that does nothing: a handled signal can interrupt a system call
    in any thread, rerun's native ones too, while an ignored one never reaches them. A viewer
    this process starts (``--view``) gets them back (``live.spawn_viewer``).
    """
    for sig in CLOSING_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    inp = os.fdopen(os.dup(0), "rb", buffering=1 << 20)
    out = os.dup(1)
    os.dup2(2, 1)  # a stray print cannot corrupt the frames
    null = os.open(os.devnull, os.O_RDONLY)
    os.dup2(null, 0)
    root = logging.getLogger()
    root.addHandler(_Relay(out))
    root.setLevel(logging.INFO)
    logging.getLogger("rerun").setLevel(logging.WARNING)
    messages: queue.SimpleQueue[Any] = queue.SimpleQueue()
    threading.Thread(target=_reader, args=(inp, messages), name="pipe", daemon=True).start()
    try:
        return serve(messages)
    except Exception:
        logging.getLogger("sitl.recording").exception("recording process failed")
        return 1


if __name__ == "__main__":
    sys.exit(main())
