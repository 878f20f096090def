"""ArduSub mode numbers and the limits the mode logic validates targets against (SI)."""

from __future__ import annotations

import enum
from dataclasses import dataclass


class Mode(enum.IntEnum):
    """Supported modes, numbered as ArduSub's ``Mode::Number``."""

    STABILIZE = 0
    ALT_HOLD = 2
    AUTO = 3
    GUIDED = 4
    CIRCLE = 7
    SURFACE = 9
    POSHOLD = 16
    MANUAL = 19
    SURFTRAK = 21


#: Every ArduSub mode number and name (for refusal messages).
ARDUSUB_MODE_NAMES = {
    0: "STABILIZE", 1: "ACRO", 2: "ALT_HOLD", 3: "AUTO", 4: "GUIDED", 7: "CIRCLE",
    9: "SURFACE", 16: "POSHOLD", 19: "MANUAL", 20: "MOTOR_DETECT", 21: "SURFTRAK",
}  # fmt: skip


@dataclass(frozen=True, slots=True, kw_only=True)
class Limits:
    """Limits the mode logic validates targets against (SI)."""

    depth_max: float  # m
    pitch_max: float  # rad
    yaw_rate_max: float  # rad/s
    fin_max: float  # rad
    rpm_max: float  # rpm
    speed_max: float  # m/s
