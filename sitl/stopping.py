"""What stops a SITL process cleanly: its closing signals, and a parent's lifeline.

Ctrl-C (SIGINT), ``kill`` (SIGTERM) and a closed terminal (SIGHUP) set the process's stop
flag; the run loop ends at the next step boundary and the recording is closed. ``--lifeline``
adds standard input closing: a parent that starts the SITL with a pipe as its standard input
(``ground.spawn``: the pytest fixture, ``remus-ground run --spawn``, a campaign's SITL runs)
holds the other end, and when the parent ends in any way, even by SIGKILL or a CI job's
timeout, the kernel closes it and the SITL stops instead of running on alone at full speed.
Only standard library imports: the recording's processes take ``CLOSING_SIGNALS`` from here.
"""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading
from typing import Any

log = logging.getLogger("remus-sitl")

#: The signals that close a SITL (Ctrl-C, ``kill``, a closed terminal).
CLOSING_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
#: Bytes read at a time from the lifeline (what a parent writes is ignored).
LIFELINE_READ = 4096


class StopFlag:
    """Stop flag set by ``CLOSING_SIGNALS`` (async-signal safe: an Event's set) or the lifeline.

    Also the stop of a campaign run's SITL process (``ground.campaign.host``).
    """

    def __init__(self) -> None:
        self.flag = threading.Event()

    def is_set(self) -> bool:
        """Whether a stop was asked for."""
        return self.flag.is_set()

    def __call__(self, signum: int, frame: Any) -> None:
        """The signal handler."""
        self.flag.set()


def stop_flag(*, lifeline: bool, fd: int | None = None) -> StopFlag:
    """A stop flag set by ``CLOSING_SIGNALS`` and, with ``lifeline``, by ``fd`` ending.

    ``fd`` defaults to standard input's. Call from the main thread (signal handlers).
    """
    stop = StopFlag()
    for s in CLOSING_SIGNALS:
        signal.signal(s, stop)
    if lifeline:
        watch_lifeline(stop, sys.stdin.fileno() if fd is None else fd)
    return stop


def watch_lifeline(stop: StopFlag, fd: int) -> threading.Thread:
    """Set ``stop`` when file descriptor ``fd`` ends (its writer closed it, or died).

    The watching thread reads the descriptor itself (``os.read``), not ``sys.stdin``: a thread
    blocked in a buffered reader at interpreter exit holds its lock, and the interpreter
    aborts closing it.
    """

    def wait() -> None:
        try:
            while os.read(fd, LIFELINE_READ):
                pass
        except OSError:  # closed under us: the same as its end
            pass
        if not stop.is_set():
            log.info("standard input closed (--lifeline): stopping")
        stop.flag.set()

    thread = threading.Thread(target=wait, name="lifeline", daemon=True)
    thread.start()
    return thread
