"""Per-endpoint stream rates (ArduPilot's SRn_*) and the servo outputs (SERVOn_FUNCTION).

ArduPilot has one SRn_ set per serial port; here n is the endpoint (``--out`` in order: 0 is
127.0.0.1:14550, 1 is :14540 by default). A set changes that group's rate on every link of
the endpoint and is where the endpoint's new links start; REQUEST_DATA_STREAM from a client
changes only that client's link (several clients share an endpoint here, one each in
ArduPilot) and leaves the parameter alone. SET_MESSAGE_INTERVAL stays sticky over both.
"""

from __future__ import annotations

from sitl.mavlink.link import LinkSet
from sitl.mavlink.param_hooks import Hook
from sitl.mavlink.parameters import INT16, Param
from sitl.mavlink.pilot_telemetry import SERVO_FUNCTIONS
from sitl.mavlink.streams import GROUPS

#: SRn_ suffix -> MAV_DATA_STREAM id (ArduPilot's stream names; its SRn_PARAMS and SRn_ADSB
#: have nothing to carry here).
STREAMS = {"RAW_SENS": 1, "EXT_STAT": 2, "RC_CHAN": 3, "RAW_CTRL": 4, "POSITION": 6,
           "EXTRA1": 10, "EXTRA2": 11, "EXTRA3": 12}  # fmt: skip
MAX_RATE_HZ = 50


def stream_params(links: LinkSet, *, endpoints: int) -> list[Param]:
    """SRn_* for n = 0 .. endpoints - 1."""

    def hook(index: int, group: int) -> Hook:
        def apply(value: float) -> str | None:
            if index < len(links.rates):
                links.set_stream_rate(index, group, value)
            return None

        return apply

    return [
        Param(name=f"SR{n}_{name}", ptype=INT16, default=GROUPS[group][0], lo=0, hi=MAX_RATE_HZ,
              unit="Hz", family=f"SRn_{name}",
              doc=f"stream rate of the {name} group on endpoint n (--out order)",
              apply=hook(n, group))
        for n in range(endpoints) for name, group in STREAMS.items()
    ]  # fmt: skip


def servo_params(functions: list[int]) -> list[Param]:
    """SERVO1..8_FUNCTION: what each output of SERVO_OUTPUT_RAW carries."""
    names = ", ".join(f"{k} {v}" for k, v in SERVO_FUNCTIONS.items())

    def hook(index: int) -> Hook:
        def apply(value: float) -> str | None:
            if int(value) not in SERVO_FUNCTIONS or value != int(value):
                return f"{value:g} is not an output of this vehicle ({names})"
            functions[index] = int(value)
            return None

        return apply

    return [
        Param(name=f"SERVO{n + 1}_FUNCTION", ptype=INT16, default=functions[n], lo=0, hi=200,
              family="SERVOn_FUNCTION", doc=f"output n of SERVO_OUTPUT_RAW: {names}",
              apply=hook(n))
        for n in range(len(functions))
    ]  # fmt: skip
