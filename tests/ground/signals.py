"""Children that a test interrupts with SIGINT, started as a terminal's foreground job is.

A test runner started in the background (``cmd &`` in a script without job control, as some
CI runners do) runs with SIGINT ignored, and every child inherits that; Python then never
raises KeyboardInterrupt, and a command that Ctrl-C ends in a terminal runs on. Passed as
``preexec_fn``, this gives the child the default disposition a terminal gives it.
"""

from __future__ import annotations

import signal


def default_sigint() -> None:
    """In the child before exec: SIGINT back to its default (the interpreter's Ctrl-C)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
