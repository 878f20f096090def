"""Recording file names and the writability check made before a recording starts (no rerun)."""

from __future__ import annotations

import os
from datetime import datetime
from pathlib import Path

#: Refuse to start a recording with less free space than this on the target file system (B).
MIN_FREE_BYTES = 64 * 2**20


class RecordingError(RuntimeError):
    """The recording cannot be written (missing directory, unwritable path, disk full)."""


def default_recording_path(now: datetime, *, directory: Path = Path(".")) -> Path:
    """Timestamped recording file name, e.g. ``remus-20250101T120000.rrd``.

    Args:
        now: Start time of the run (local or UTC, as the caller prefers).
        directory: Folder for the file (default: the working directory).

    Returns:
        ``directory / "remus-<YYYYmmddTHHMMSS>.rrd"``.
    """
    return directory / f"remus-{now:%Y%m%dT%H%M%S}.rrd"


def check_writable(path: Path, min_free_bytes: int) -> None:
    """Create the file, write and sync a probe, and check the free space; raise on failure.

    Args:
        path: Recording file to create (overwritten).
        min_free_bytes: Free space required on its file system (B).

    Raises:
        RecordingError: the directory is missing, the path is a directory or unwritable, or
            the file system has less than ``min_free_bytes`` free.
    """
    parent = path.parent
    if not parent.is_dir():
        raise RecordingError(f"cannot record to {path}: directory {parent} does not exist")
    if path.is_dir():
        raise RecordingError(f"cannot record to {path}: it is a directory")
    try:
        with path.open("wb") as f:
            f.write(b"\0" * 4096)
            f.flush()
            os.fsync(f.fileno())
        st = os.statvfs(parent)
    except OSError as e:
        raise RecordingError(f"cannot record to {path}: {e.strerror or e}") from None
    free = st.f_bavail * st.f_frsize
    if free < min_free_bytes:
        path.unlink(missing_ok=True)
        raise RecordingError(
            f"cannot record to {path}: only {free / 2**20:.0f} MiB free on {parent}, "
            f"need {min_free_bytes / 2**20:.0f} MiB"
        )
