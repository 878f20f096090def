"""Value types of the simulation core: its configuration, its read-outs, its recorder."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

import autopilot as ap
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


class Recorder(Protocol):
    """Where a run is recorded (``sitl.recording.Recorder``, or ``NullRecorder``)."""

    def record(
        self, t: float, *, state: np.ndarray, command: ap.ActuatorCommand,
        setpoint: ap.Setpoint, ap_state: ControllerFields, mode: str, armed: bool = True,
    ) -> None:  # fmt: skip
        """One row per physics step at simulated time t (s)."""
        ...

    def record_packed(
        self, t: float, state: np.ndarray, ctl: np.ndarray, command: ap.ActuatorCommand | None,
        setpoint: ap.Setpoint, mode: Any, armed: bool,
    ) -> None:  # fmt: skip
        """``record`` from the engine's own arrays (kept, never written again; packed ``ctl``)."""
        ...

    # Optional: ``step_rows() -> sitl.recording.rows.StepRows | None``, the block the engine
    # writes each step's row into itself (``sitl.recording.Recorder`` at the full rate); a
    # recorder without it, or returning None, gets ``record_packed`` every step.

    def event(self, t: float, text: str, *, level: str = "INFO") -> None:
        """One event at simulated time t (s)."""
        ...

    def mission(self, t: float, points_ned: np.ndarray, labels: Sequence[str] = ()) -> None:
        """The planned mission (n x 3 NED points, m) from simulated time t (s) on."""
        ...

    def fence(self, t: float, strips: Sequence[np.ndarray], inclusion: Sequence[bool]) -> None:
        """The geofence's zones (closed n x 3 NED outlines, m; inclusion or not) from t on."""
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
