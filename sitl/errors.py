"""Which exceptions are user errors at start-up (printed as one line, exit code 1)."""

from __future__ import annotations


def is_startup_error(exc: BaseException) -> bool:
    """Bad vehicle/gains/script file, endpoint in use, unwritable recording path."""
    from autopilot import GainsFileError
    from sitl.endpoints import EndpointError
    from sitl.plant import VehicleFileError
    from sitl.script import ScriptError

    known: tuple[type[BaseException], ...] = (
        GainsFileError, VehicleFileError, EndpointError, ScriptError,
    )  # fmt: skip
    try:
        from sitl.recording import RecordingError

        known += (RecordingError,)
    except ImportError:
        pass
    return isinstance(exc, known)
