"""Value types of the simulation core: its configuration, its read-outs, its recorder."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

import autopilot as ap
from autopilot import layout as al
from sitl.geo import Home


@dataclass(frozen=True, slots=True, kw_only=True)
class SimConfig:
    """How a simulation runs.

    Attributes:
        home: Home at the water surface; also the NED origin (fixed for the run).
        dt: Physics step (s).
        autopilot_divisor: The autopilot runs every this many physics steps.
    """

    home: Home
    dt: float = 0.01
    autopilot_divisor: int = 1


@dataclass(frozen=True, slots=True, kw_only=True)
class Targets:
    """What the vehicle is trying to do (SI, rad); None where a channel is not controlled.

    Attributes:
        depth: Depth target (m), in depth modes.
        pitch: The smoothed pitch reference theta_d the inner loop tracks (rad), also in
            depth modes (the depth loop's demand); the raw setpoint while disarmed.
        pitch_setpoint: The accepted pitch setpoint (rad) while the vertical channel holds a
            pitch (GUIDED SET_ATTITUDE_TARGET, STABILIZE), else None.
        heading: Heading target (rad, NED).
        yaw_rate: Yaw-rate target (rad/s, body).
        speed: Speed target through the water (m/s).
        rpm: Propeller command (rpm).
    """

    depth: float | None
    pitch: float | None
    pitch_setpoint: float | None
    heading: float | None
    yaw_rate: float | None
    speed: float | None
    rpm: float


class ControllerFields(Protocol):
    """The controller-state fields a recorder reads (``AutopilotState`` has them)."""

    @property
    def z_d(self) -> float:
        """Smoothed depth reference (m)."""
        ...

    @property
    def theta_d(self) -> float:
        """Pitch reference (rad)."""
        ...

    @property
    def psi_d(self) -> float:
        """Heading reference (rad)."""
        ...

    @property
    def r_d(self) -> float:
        """Yaw-rate reference (rad/s)."""
        ...


class ControllerView:
    """The controller state's float fields read from its packed vector, as attributes.

    What the recorder gets every step: unpacking a whole ``AutopilotState`` each step would
    cost more than the compiled step it records. Every float field of ``AutopilotState`` reads
    by name; the four the recorder plots are properties.
    """

    __slots__ = ("_vector",)

    def __init__(self, vector: Callable[[], np.ndarray]) -> None:
        self._vector = vector

    @property
    def z_d(self) -> float:
        """Smoothed depth reference (m)."""
        return float(self._vector()[al.A_Z_D])

    @property
    def theta_d(self) -> float:
        """Pitch reference (rad)."""
        return float(self._vector()[al.A_THETA_D])

    @property
    def psi_d(self) -> float:
        """Heading reference (rad)."""
        return float(self._vector()[al.A_PSI_D])

    @property
    def r_d(self) -> float:
        """Yaw-rate reference (rad/s)."""
        return float(self._vector()[al.A_R_D])

    def __getattr__(self, name: str) -> float:
        try:
            return float(self._vector()[_FIELD_INDEX[name]])
        except KeyError:
            raise AttributeError(name) from None


#: AutopilotState's float fields -> their index in the packed controller state.
_FIELD_INDEX = {
    "z_d": al.A_Z_D, "z_dot_d": al.A_Z_DOT_D, "theta_d": al.A_THETA_D, "q_d": al.A_Q_D,
    "psi_d": al.A_PSI_D, "r_d": al.A_R_D, "n_cmd": al.A_N_CMD, "psi_dot_d": al.A_PSI_DOT_D,
    "r_dot_d": al.A_R_DOT_D, "u_d": al.A_U_D, "z_int": al.A_Z_INT,
    "theta_int": al.A_THETA_INT, "psi_int": al.A_PSI_INT, "r_int": al.A_R_INT,
    "u_int": al.A_U_INT, "delta_s_cmd": al.A_DELTA_S_CMD, "delta_r_cmd": al.A_DELTA_R_CMD,
    "ds_bump": al.A_DS_BUMP, "dr_bump": al.A_DR_BUMP,
}  # fmt: skip


class Recorder(Protocol):
    """Where a run is recorded (``sitl.recording.Recorder``, or ``NullRecorder``)."""

    def record(
        self, t: float, *, state: np.ndarray, command: ap.ActuatorCommand,
        setpoint: ap.Setpoint, ap_state: ControllerFields, mode: str, armed: bool = True,
    ) -> None:  # fmt: skip
        """One row per physics step at simulated time t (s)."""
        ...

    def event(self, t: float, text: str, *, level: str = "INFO") -> None:
        """One event at simulated time t (s)."""
        ...

    def mission(self, t: float, points_ned: np.ndarray, labels: Sequence[str] = ()) -> None:
        """The planned mission (n x 3 NED points, m) from simulated time t (s) on."""
        ...

    def environment(
        self, t: float | None = None, *, seafloor: Any = None, current: Any = None
    ) -> None:
        """The seafloor and/or current (plain arrays) from simulated time t (s; None: static)."""
        ...

    def navigation(
        self, t: float, *, truth: tuple[float, float], estimate: tuple[float, float],
        pos_sd_m: float,
    ) -> None:  # fmt: skip
        """The navigation estimate beside the truth at simulated time t (s; m, NED)."""
        ...

    def close(self) -> None:
        """Finish the recording."""
        ...
