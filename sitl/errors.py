"""Which exceptions are user errors at start-up (printed as one line, exit code 1)."""

from __future__ import annotations

from autopilot import GainsFileError
from sitl.mavlink.endpoints import EndpointError
from sitl.mavlink.param_store import ParamFileError
from sitl.mavlink.script import ScriptError
from sitl.ocean import EnvironmentFileError
from sitl.plant import VehicleFileError
from sitl.recording.files import RecordingError

STARTUP_ERRORS: tuple[type[BaseException], ...] = (
    GainsFileError, VehicleFileError, EndpointError, ScriptError, RecordingError, ParamFileError,
    EnvironmentFileError,
)  # fmt: skip


def is_startup_error(exc: BaseException) -> bool:
    """A bad vehicle/gains/script/parameter/environment file, a port in use, a bad recording."""
    return isinstance(exc, STARTUP_ERRORS)
