"""The recorder used when recording is off: the same methods, no rerun import."""

from __future__ import annotations

from typing import Any


class NullRecorder:
    """A recorder that records nothing (recording turned off); same methods as ``Recorder``."""

    def record(
        self,
        t: float,
        *,
        state: Any,
        command: Any,
        setpoint: Any,
        ap_state: Any,
        mode: str,
        armed: bool = True,
    ) -> None:
        """Do nothing."""

    def record_packed(
        self, t: float, state: Any, ctl: Any, command: Any, setpoint: Any, mode: Any,
        armed: bool,
    ) -> None:  # fmt: skip
        """Do nothing."""

    def event(self, t: float, text: str, *, level: str = "INFO") -> None:
        """Do nothing."""

    def mission(self, t: float, points_ned: Any, labels: Any = ()) -> None:
        """Do nothing."""

    def fence(self, t: float, strips: Any, inclusion: Any) -> None:
        """Do nothing."""

    def environment(
        self, t: float | None = None, *, seafloor: Any = None, current: Any = None
    ) -> None:
        """Do nothing."""

    def navigation(self, t: float, *, truth: Any, estimate: Any, pos_sd_m: float) -> None:
        """Do nothing."""

    def close(self) -> None:
        """Do nothing."""
