"""Recording options: ``RecorderConfig`` and the command-line flags that build it (no rerun).

``remus-sitl`` adds the flags with ``add_arguments`` and turns them into a ``RecorderConfig``
with ``config_from_args``; nothing here imports rerun, so a bad flag is reported before rerun
loads (and ``quiet_rerun_connection_logs`` can still take effect).
"""

from __future__ import annotations

import argparse
import math
import os
from dataclasses import dataclass
from typing import Any

from sitl.recording.target import (
    DEFAULT_VIEW_PORT,
    RERUN_QUIET_LOG,
    LiveTarget,
    connect_target,
    view_target,
)

#: The rerun application id of every recording.
APPLICATION_ID = "remus_sitl"


@dataclass(frozen=True, slots=True, kw_only=True)
class RecorderConfig:
    """How a recording is made.

    Attributes:
        record_hz: Rate of the time series (Hz); None = every physics step. Must divide the
            physics rate; events, mode/arming changes and setpoint steps stay exact.
        dt: Physics step (s).
        live: Also stream to this viewer (``--view`` / ``--connect``); None = file only.
        hull_length_m: Hull length for the 3D view (m, the vehicle file's ``length``).
        hull_diameter_m: Hull diameter for the 3D view (m, the vehicle file's ``diameter``).
        freeze_gc: Once rerun is loaded, freeze the objects it brought out of the cyclic
            garbage collector (``gc.freeze``), as the SITL loop froze those loaded before
            its first HEARTBEAT: a full collection over them would stall a step now and then.
        process: Write the file in a recording process of its own (``process``): the
            columns and rerun run on another core, the loop only hands its rows over.
            False: in this process (``writer.Writer``), as a library user expects.
    """

    record_hz: float | None = None
    dt: float = 0.01
    live: LiveTarget | None = None
    hull_length_m: float = 1.33
    hull_diameter_m: float = 0.191
    freeze_gc: bool = False
    process: bool = False


def quiet_rerun_connection_logs() -> None:
    """Before rerun is imported: drop its gRPC-client log lines unless RUST_LOG is set.

    With a live view the recorder reports a viewer that cannot be reached or goes away in one
    line; rerun would add its own error lines (and again at exit). A user's RUST_LOG wins.
    """
    os.environ.setdefault("RUST_LOG", RERUN_QUIET_LOG)


def _record_hz(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"want a rate in Hz > 0, got {text!r}")
    return value


def _view(text: str) -> LiveTarget:
    if not text.isdigit() or not 0 < int(text) < 65536:
        raise argparse.ArgumentTypeError(f"want a port 1..65535, got {text!r}")
    return view_target(int(text))


def _connect(text: str) -> LiveTarget:
    try:
        return connect_target(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_arguments(p: argparse.ArgumentParser) -> None:
    """``--view [PORT]``, ``--connect URL``, ``--record-hz N``, ``--record-process``."""
    live = p.add_mutually_exclusive_group()
    live.add_argument(
        "--view",
        nargs="?",
        const=view_target(DEFAULT_VIEW_PORT),
        type=_view,
        metavar="PORT",
        help=f"also stream to a local rerun viewer started on 127.0.0.1:PORT (default "
        f"{DEFAULT_VIEW_PORT}; a viewer already there is used)",
    )
    live.add_argument(
        "--connect",
        type=_connect,
        metavar="URL",
        help="also stream to a running viewer: rerun+http://HOST:PORT/proxy, HOST:PORT or PORT",
    )
    p.add_argument(
        "--record-hz",
        type=_record_hz,
        metavar="N",
        help="record the time series at N Hz, a divisor of the 100 Hz physics rate (default: "
        "every step); events, mode changes and setpoint steps stay exact",
    )
    p.add_argument(
        "--record-process",
        action="store_true",
        help="write the recording in a process of its own: the loop no longer pauses for each "
        "file chunk and a killed SITL loses at most its last 0.25 s; costs a second Python "
        "(about 110 MiB) and, at --speedup max, more CPU per simulated second",
    )


def check_arguments(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Exit with a usage error for flags that need a recording when there is none."""
    if getattr(args, "no_record", False) and (args.view or args.connect or args.record_hz
                                              or args.record_process):  # fmt: skip
        parser.error("--view, --connect, --record-hz and --record-process need a recording: "
                     "drop --no-record")  # fmt: skip


def config_from_args(args: argparse.Namespace, *, model: Any, dt: float) -> RecorderConfig:
    """The ``RecorderConfig`` of the flags, the vehicle's hull size and the physics step.

    Args:
        args: Parsed flags (``add_arguments``).
        model: The vehicle model (``params.length``, ``params.diameter`` in m).
        dt: Physics step (s).
    """
    live = args.view or args.connect
    if live is not None:
        quiet_rerun_connection_logs()
    return RecorderConfig(
        record_hz=args.record_hz,
        dt=dt,
        live=live,
        hull_length_m=model.params.length,
        hull_diameter_m=model.params.diameter,
        freeze_gc=True,  # the SITL process (its loop freezes the start-up objects too)
        process=getattr(args, "record_process", False),  # a recording process of its own
    )
