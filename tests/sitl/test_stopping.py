"""sitl/stopping.py: the closing signals and the lifeline set the stop flag."""

from __future__ import annotations

import os
import signal

from sitl.stopping import CLOSING_SIGNALS, stop_flag

#: Wall seconds the lifeline's thread may take to see its pipe's end.
SEE_END_S = 10.0


def test_the_lifeline_sets_the_flag_when_its_writer_closes_not_before():
    r, w = os.pipe()
    stop = stop_flag(lifeline=True, fd=r)
    try:
        os.write(w, b"anything a parent writes is ignored")
        assert not stop.flag.wait(0.3), "want no stop while the writer holds the pipe"
        os.close(w)
        assert stop.flag.wait(SEE_END_S), f"want a stop within {SEE_END_S:g} s of the pipe's end"
    finally:
        os.close(r)
        for s in CLOSING_SIGNALS:
            signal.signal(s, signal.default_int_handler if s == signal.SIGINT else signal.SIG_DFL)


def test_each_closing_signal_sets_the_flag():
    saved = {s: signal.getsignal(s) for s in CLOSING_SIGNALS}
    try:
        for s in CLOSING_SIGNALS:
            stop = stop_flag(lifeline=False)
            assert not stop.is_set()
            signal.raise_signal(s)
            assert stop.is_set(), f"want {signal.Signals(s).name} to set the stop flag"
    finally:
        for s, handler in saved.items():
            signal.signal(s, handler)
