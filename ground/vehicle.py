"""``Vehicle``: a client for any ArduSub-compatible vehicle, over pymavlink only.

Example::

    from ground import Vehicle, Near
    with Vehicle.connect("udpin:127.0.0.1:14550") as sub:
        sub.arm()
        sub.set_mode("GUIDED")
        sub.set_depth(10.0)
        sub.wait_until(depth_m=Near(10.0, tol=0.2), timeout_s=60)

Every setter confirms acceptance (COMMAND_ACK ACCEPTED, or for setpoint messages the echoed
POSITION_TARGET_* / ATTITUDE_TARGET) or raises :class:`ground.errors.CommandDenied`. Waits run
in the vehicle's simulated time (``time_boot_ms``); a silent link raises LinkLostError.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from types import TracebackType
from typing import Any

from pymavlink import mavutil

from ground import commands, mission, params
from ground.conditions import compile_check
from ground.errors import ConnectError, LinkLostError, WaitTimeout
from ground.link import Link, is_vehicle_heartbeat
from ground.telemetry import Telemetry, TelemetryTracker

#: Propeller limit of the REMUS 100 SITL's default vehicle (rpm); rpm <-> throttle % on the wire.
#: Used when the vehicle has no ``RPM_MAX`` parameter.
REMUS_MAX_RPM = 6000.0
#: Wall seconds to wait for the ``RPM_MAX`` PARAM_VALUE at connect.
RPM_MAX_READ_S = 1.0
LINK_TIMEOUT_S = 5.0  # wall seconds of silence before a wait gives up (MAVProxy uses 5 s)
SITL_DT_S = 0.01  # remus-sitl's physics step, for step()
STEP_POLL_S = 0.02  # wall seconds between time checks while step() waits


class Vehicle:
    """A connected vehicle. Create with :meth:`connect` (or :meth:`listen` + :meth:`wait`)."""

    def __init__(self, link: Link, *, ack_timeout_s: float, max_rpm: float | None) -> None:
        self._link = link
        self.ack_timeout_s = ack_timeout_s
        self._read_max_rpm = max_rpm is None
        self.max_rpm = REMUS_MAX_RPM if max_rpm is None else max_rpm
        self.target_system = 0
        self.target_component = 0

    @classmethod
    def listen(
        cls,
        url: str = "udpin:127.0.0.1:0",
        *,
        source_system: int = 255,
        source_component: int = 190,
        ack_timeout_s: float = 3.0,
        max_rpm: float | None = None,
    ) -> Vehicle:
        """Open the link without waiting; call :meth:`wait` next (``local_port`` is bound)."""
        link = Link(url, source_system=source_system, source_component=source_component)
        return cls(link, ack_timeout_s=ack_timeout_s, max_rpm=max_rpm)

    @classmethod
    def connect(
        cls,
        url: str,
        *,
        timeout_s: float = 10.0,
        source_system: int = 255,
        source_component: int = 190,
        signing_key: bytes | None = None,
        ack_timeout_s: float = 3.0,
        max_rpm: float | None = None,
    ) -> Vehicle:
        """Open ``url`` (pymavlink syntax, e.g. ``udpin:127.0.0.1:14550``) and wait for a vehicle.

        Args:
            url: pymavlink connection string.
            timeout_s: wall seconds to wait for the vehicle's HEARTBEAT.
            source_system: our MAVLink system id (255 = the usual GCS id).
            source_component: our component id (190 = MAV_COMP_ID_MISSIONPLANNER).
            signing_key: 32-byte MAVLink 2 signing key; outgoing packets are signed.
            ack_timeout_s: wall seconds a setter waits for its ACK or echo.
            max_rpm: the vehicle's propeller limit (rpm), for rpm <-> throttle % on the wire;
                None reads the vehicle's ``RPM_MAX`` parameter at connect (REMUS_MAX_RPM if
                it has none).

        Raises:
            ConnectError: nothing answered on ``url`` within ``timeout_s``.
        """
        vehicle = cls.listen(
            url,
            source_system=source_system,
            source_component=source_component,
            ack_timeout_s=ack_timeout_s,
            max_rpm=max_rpm,
        )
        try:
            vehicle.wait(timeout_s=timeout_s, signing_key=signing_key)
        except BaseException:
            vehicle.close()
            raise
        return vehicle

    @property
    def url(self) -> str:
        """The pymavlink URL of the link."""
        return self._link.url

    @property
    def local_port(self) -> int | None:
        """The local UDP port we listen on (None for non-UDP links)."""
        return self._link.local_port

    def wait(self, *, timeout_s: float = 10.0, signing_key: bytes | None = None) -> None:
        """Wait for the first vehicle HEARTBEAT and lock onto its system/component ids."""
        if signing_key is not None and len(signing_key) != 32:
            raise ValueError(f"signing_key must be 32 bytes, got {len(signing_key)}")
        with self._link.subscribe({"HEARTBEAT"}) as sub:
            beat = sub.wait_for(is_vehicle_heartbeat, timeout_s)
        if beat is None:
            raise ConnectError(f"no vehicle heartbeat on {self.url} within {timeout_s:g} s")
        if signing_key is not None:
            self._link.setup_signing(signing_key)
        self.target_system = beat.get_srcSystem()
        self.target_component = beat.get_srcComponent()
        if self._read_max_rpm:
            value = commands.read_param(self._ctx(), "RPM_MAX", timeout_s=RPM_MAX_READ_S)
            if value is not None and math.isfinite(value) and value > 0.0:
                self.max_rpm = value  # else REMUS_MAX_RPM
        tracker = TelemetryTracker(
            target_system=self.target_system,
            target_component=self.target_component,
            max_rpm=self.max_rpm,
        )
        tracker.update(beat)
        with self._link.cond:
            self._link.tracker = tracker
            self._link.last_rx_wall = time.monotonic()

    def close(self) -> None:
        """Close the link (idempotent)."""
        self._link.close()

    def __enter__(self) -> Vehicle:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    # -- telemetry ---------------------------------------------------------------------------

    @property
    def telemetry(self) -> Telemetry:
        """The latest telemetry snapshot."""
        with self._link.cond:
            tracker = self._link.tracker
            return tracker.snapshot() if tracker else Telemetry()

    @property
    def time_boot_s(self) -> float:
        """The vehicle's simulated time since boot (s)."""
        return self.telemetry.time_boot_s

    def wait_until(
        self,
        predicate: Callable[[Telemetry], bool] | None = None,
        /,
        *,
        timeout_s: float,
        hold_s: float = 0.0,
        want: str | None = None,
        **fields: Any,
    ) -> Telemetry:
        """Wait, in simulated time, until the condition holds (for ``hold_s`` if given).

        Args:
            predicate: optional ``f(telemetry) -> bool``.
            timeout_s: simulated seconds by which the condition must start holding.
            hold_s: simulated seconds it must then keep holding without a break; a break
                restarts the hold, which must still start within ``timeout_s``.
            want: description of ``predicate`` for failure messages.
            **fields: Telemetry field conditions, e.g. ``depth_m=Near(10, tol=0.2)``.

        Returns:
            The telemetry at which the wait succeeded.

        Raises:
            WaitTimeout: "want X (± tol) got Y at t=..." when the budget ran out.
            LinkLostError: the vehicle went silent for LINK_TIMEOUT_S wall seconds.
        """
        check = compile_check(predicate, fields, want=want)
        link = self._link
        with link.cond:
            if link.tracker is None:
                raise ConnectError("wait_until before the vehicle connected")
            start: float | None = None
            held_since: float | None = None
            broke = ""
            prev: float | None = None  # time of the previous look: entries are judged to it
            while True:
                tel = link.tracker.snapshot()
                now = tel.time_boot_s
                if start is None and link.tracker.has_time:
                    start = now
                late = start is not None and now > start + timeout_s
                if check.predicate(tel):
                    # The hold may have begun any time since the previous look (at
                    # --speedup max the client sees sparse samples): give it that benefit.
                    if held_since is None and (
                        prev is None or start is None or prev <= start + timeout_s
                    ):
                        held_since = now
                    if held_since is not None and now - held_since >= hold_s:
                        return tel
                elif held_since is not None:
                    # A break restarts the hold, as the ArduPilot autotest's minimum_duration
                    # does: "settles by T" means a hold that starts by T, not the first entry.
                    broke = f" (held from t={held_since:.2f} s, lost at t={now:.2f} s)"
                    held_since = None
                prev = now
                if late and held_since is None:
                    raise WaitTimeout(
                        f"want {check.describe_want()} got {check.describe_got(tel)} "
                        f"at t={now:.2f} s{broke} "
                        f"(budget {timeout_s:g} s from t={start or 0.0:.2f} s)"
                    )
                if time.monotonic() - link.last_rx_wall > LINK_TIMEOUT_S:
                    raise LinkLostError(
                        f"vehicle on {self.url} silent for {LINK_TIMEOUT_S:g} s while waiting "
                        f"for {check.describe_want()} (last t={now:.2f} s)"
                    )
                link.cond.wait(0.5)

    def sleep(self, duration_s: float) -> Telemetry:
        """Let ``duration_s`` simulated seconds pass."""
        end = self.time_boot_s + duration_s
        return self.wait_until(
            lambda t: t.time_boot_s >= end, timeout_s=duration_s + 1.0, want=f"t >= {end:.2f}"
        )

    # -- commands ----------------------------------------------------------------------------

    def _ctx(self) -> commands.Context:
        return commands.Context(
            link=self._link,
            target_system=self.target_system,
            target_component=self.target_component,
            ack_timeout_s=self.ack_timeout_s,
        )

    def command(self, command: int, *params: float, what: str | None = None) -> None:
        """Send COMMAND_LONG ``command`` (up to 7 params) and require ACCEPTED."""
        commands.command_long(self._ctx(), command, params, what=what or f"command {command}")

    def arm(self, *, force: bool = False) -> None:
        """Arm (MAV_CMD_COMPONENT_ARM_DISARM) and wait until the HEARTBEAT says armed."""
        commands.arm(self._ctx(), armed=True, force=force)
        self._wait_heartbeat_state(lambda t: t.armed, "armed")

    def disarm(self, *, force: bool = False) -> None:
        """Disarm and wait until the HEARTBEAT says disarmed."""
        commands.arm(self._ctx(), armed=False, force=force)
        self._wait_heartbeat_state(lambda t: not t.armed, "disarmed")

    def set_mode(self, name: str) -> None:
        """Switch to an ArduSub mode by name (``GUIDED``, ``ALT_HOLD``, ...) and confirm it."""
        number = commands.set_mode(self._ctx(), name)
        self._wait_heartbeat_state(lambda t: t.custom_mode == number, f"mode {name.upper()}")

    def set_depth(self, depth_m: float) -> None:
        """Command a depth (m, positive down); confirmed by POSITION_TARGET_GLOBAL_INT."""
        commands.set_depth(self._ctx(), depth_m)

    def set_heading(self, heading_deg: float) -> None:
        """Command a heading (deg from north, clockwise) with MAV_CMD_CONDITION_YAW."""
        commands.set_heading(self._ctx(), heading_deg)

    def set_yaw_rate(self, yaw_rate_deg_s: float) -> None:
        """Command a yaw rate (deg/s, + turns to starboard); confirmed by the echo."""
        commands.set_yaw_rate(self._ctx(), yaw_rate_deg_s)

    def set_pitch(self, pitch_deg: float) -> None:
        """Command a pitch angle (deg, nose up +) with SET_ATTITUDE_TARGET."""
        tel = self.telemetry
        yaw_deg = tel.heading_target_deg if tel.heading_target_deg is not None else tel.heading_deg
        commands.set_pitch(self._ctx(), pitch_deg, yaw_deg=yaw_deg or 0.0)

    def set_speed(self, speed_m_s: float) -> None:
        """Command a speed through the water (m/s) with MAV_CMD_DO_CHANGE_SPEED."""
        commands.set_speed(self._ctx(), speed_m_s)

    def set_rpm(self, rpm: float) -> None:
        """Command the propeller directly (rev/min, negative astern, |rpm| <= max_rpm)."""
        commands.set_rpm(self._ctx(), rpm, max_rpm=self.max_rpm)

    def upload_mission(self, path: str | Path) -> int:
        """Upload a QGC WPL 110 file; return the number of items sent."""
        return mission.upload(self._ctx(), Path(path))

    def download_mission(self, path: str | Path) -> int:
        """Download the vehicle's mission to a QGC WPL 110 file; return the item count."""
        return mission.download(self._ctx(), Path(path))

    def start_mission(self) -> None:
        """Start the uploaded mission (MAV_CMD_MISSION_START; the vehicle switches to AUTO)."""
        commands.command_long(
            self._ctx(), mavutil.mavlink.MAV_CMD_MISSION_START, (0, 0), what="mission start"
        )

    # -- parameters and lock-step -------------------------------------------------------------

    def get_param(self, name: str) -> float:
        """A parameter's value (e.g. ``NDI_DEP_K1``); GroundError if the vehicle does not say."""
        return params.get_param(self._ctx(), name)

    def set_param(self, name: str, value: float) -> float:
        """Set a parameter; returns the echoed value, CommandDenied if the vehicle kept another."""
        return params.set_param(self._ctx(), name, value)

    def sim_time_s(self) -> float:
        """The vehicle's time now (s), asked for (REQUEST_MESSAGE SYSTEM_TIME), not streamed."""
        return params.sim_time_s(self._ctx())

    def pause(self) -> None:
        """Stop simulated time (remus-sitl's SIM_PAUSE): commands then apply at the next step."""
        self.set_param("SIM_PAUSE", 1)

    def resume(self) -> None:
        """Let simulated time run again."""
        self.set_param("SIM_PAUSE", 0)

    def step(self, steps: int) -> float:
        """While paused, run exactly ``steps`` physics steps (SIM_STEP) and wait for them.

        Returns:
            The vehicle's time (s) once the steps have run, read with a requested SYSTEM_TIME
            (streamed telemetry may lag behind, and stops while paused).
        """
        end = self.sim_time_s() + steps * SITL_DT_S
        self.set_param("SIM_STEP", steps)
        deadline = time.monotonic() + steps * SITL_DT_S + LINK_TIMEOUT_S
        while (now := self.sim_time_s()) < end - SITL_DT_S / 2:
            if time.monotonic() > deadline:
                raise WaitTimeout(
                    f"want t={end:.2f} s after {steps} steps got t={now:.2f} s (is it paused?)"
                )
            with self._link.cond:
                self._link.cond.wait(STEP_POLL_S)
        return now

    def _wait_heartbeat_state(self, done: Callable[[Telemetry], bool], what: str) -> None:
        # HEARTBEAT is at least 1 Hz wall clock, so allow that on top of the ACK timeout.
        deadline = time.monotonic() + self.ack_timeout_s + 1.5
        with self._link.cond:
            while not done(self.telemetry):
                if time.monotonic() > deadline:
                    raise WaitTimeout(
                        f"want {what} got {self.telemetry.mode} "
                        f"{'armed' if self.telemetry.armed else 'disarmed'} "
                        f"at t={self.telemetry.time_boot_s:.2f} s (command was accepted)"
                    )
                self._link.cond.wait(0.2)
