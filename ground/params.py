"""Parameters by name: read, and set with confirmation; the vehicle's time on request.

A PARAM_SET is confirmed by the PARAM_VALUE the vehicle echoes: ArduPilot and our SITL echo
the value in force, so an echo that differs from the request is a refusal (the SITL also
says why in a STATUSTEXT). Every wait is bounded by the context's ``ack_timeout_s``.
"""

from __future__ import annotations

import math
import time

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from ground.commands import Context, param_name, read_param, request_message
from ground.errors import CommandDenied, GroundError

_TRIES = 3  # PARAM_SET sends within the ACK timeout (a set is idempotent)
_REL_TOL = 1e-6  # values travel as float32


def get_param(ctx: Context, name: str) -> float:
    """A parameter's value (PARAM_REQUEST_READ).

    Raises:
        GroundError: no PARAM_VALUE for that name came back within the ACK timeout.
    """
    value = read_param(ctx, name, timeout_s=ctx.ack_timeout_s)
    if value is None:
        raise GroundError(f"no PARAM_VALUE for {name} within {ctx.ack_timeout_s:g} s")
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
    echo, reason = None, None
    with ctx.link.subscribe({"PARAM_VALUE", "STATUSTEXT"}) as sub:
        deadline = time.monotonic() + ctx.ack_timeout_s
        for attempt in range(_TRIES):
            # param_type REAL32: the vehicle casts to its own type
            ctx.link.send("param_set", **ctx.target(), param_id=name.encode(),
                          param_value=number, param_type=9)  # fmt: skip
            last = attempt == _TRIES - 1
            resend = deadline if last else time.monotonic() + ctx.ack_timeout_s / _TRIES
            while echo is None and (left := resend - time.monotonic()) > 0:
                msg = sub.get(left)
                if msg is None:
                    break
                if msg.get_type() == "STATUSTEXT":
                    reason = str(msg.text)
                elif param_name(msg) == name:
                    echo = float(msg.param_value)
            if echo is not None:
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
    msg = request_message(ctx, mavlink.MAVLINK_MSG_ID_SYSTEM_TIME)
    return float(msg.time_boot_ms) / 1000.0
