"""Parameters by name (read, and set with confirmation) and the SITL's lock-step controls.

A PARAM_SET is confirmed by the PARAM_VALUE the vehicle echoes: ArduPilot and our SITL echo
the value in force, so an echo that differs from the request is a refusal (the SITL also
says why in a STATUSTEXT).
"""

from __future__ import annotations

import math
from typing import Any

from pymavlink import mavutil

from ground.commands import Context, command_long, read_param
from ground.errors import CommandDenied, GroundError

_READ_TIMEOUT_S = 2.0
_TRIES = 3
_REL_TOL = 1e-6  # values travel as float32


def _name_of(msg: Any) -> str:
    pid = msg.param_id
    pid = pid.decode("ascii", "replace") if isinstance(pid, bytes) else str(pid)
    return pid.split("\x00", 1)[0]


def get_param(ctx: Context, name: str) -> float:
    """A parameter's value (PARAM_REQUEST_READ).

    Raises:
        GroundError: no PARAM_VALUE for that name came back.
    """
    value = read_param(ctx, name, timeout_s=_READ_TIMEOUT_S)
    if value is None:
        raise GroundError(f"no PARAM_VALUE for {name} within {_READ_TIMEOUT_S:g} s")
    return value


def set_param(ctx: Context, name: str, value: float) -> float:
    """Set a parameter and return the value the vehicle echoed.

    Raises:
        ValueError: the value is not finite or the name is longer than 16 characters.
        CommandDenied: no echo, or the vehicle kept another value (with its reason).
    """
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if len(name) > 16:
        raise ValueError(f"parameter names have at most 16 characters, got {name!r}")
    echo = None
    reason = None
    with ctx.link.subscribe({"PARAM_VALUE", "STATUSTEXT"}) as sub:
        for _ in range(_TRIES):
            ctx.link.send(
                "param_set",
                **ctx.target(),
                param_id=name.encode(),
                param_value=number,
                param_type=9,
            )  # param_type REAL32: the vehicle casts to its own type
            msg = sub.wait_for(
                lambda m: m.get_type() == "STATUSTEXT" or _name_of(m) == name,
                ctx.ack_timeout_s / _TRIES,
            )
            while msg is not None and msg.get_type() == "STATUSTEXT":
                reason = str(msg.text)
                msg = sub.wait_for(lambda m: m.get_type() == "PARAM_VALUE" and
                                   _name_of(m) == name, ctx.ack_timeout_s / _TRIES)  # fmt: skip
            if msg is not None:
                echo = float(msg.param_value)
                break
    if echo is None:
        raise CommandDenied(f"param {name}: no PARAM_VALUE echo within {ctx.ack_timeout_s:g} s")
    if not math.isclose(echo, number, rel_tol=_REL_TOL, abs_tol=_REL_TOL):
        raise CommandDenied(f"param {name} = {number:g} refused (kept {echo:g})", reason=reason)
    return echo


def sim_time_s(ctx: Context) -> float:
    """The vehicle's time now (s), from a SYSTEM_TIME asked for with MAV_CMD_REQUEST_MESSAGE.

    Streamed telemetry can lag or, while the SITL is paused, stop altogether; a requested
    SYSTEM_TIME carries the time at which the vehicle answered.

    Raises:
        CommandDenied: the request was refused or not answered.
    """
    ml = mavutil.mavlink
    with ctx.link.subscribe({"SYSTEM_TIME"}) as sub:
        command_long(ctx, ml.MAV_CMD_REQUEST_MESSAGE, (ml.MAVLINK_MSG_ID_SYSTEM_TIME,),
                     what="request SYSTEM_TIME")  # fmt: skip
        msg = sub.wait_for(lambda m: m.get_srcSystem() == ctx.target_system, ctx.ack_timeout_s)
    if msg is None:
        raise CommandDenied(f"no SYSTEM_TIME within {ctx.ack_timeout_s:g} s of the request")
    return float(msg.time_boot_ms) / 1000.0
