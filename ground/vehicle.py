"""``Vehicle``: a client for any ArduSub-compatible vehicle, over pymavlink only.

Example::

    from ground import Vehicle, Near
    with Vehicle.connect("udpin:127.0.0.1:14550") as sub:
        sub.arm()
        sub.set_mode("GUIDED")
        sub.set_depth(10.0)
        sub.wait_until(depth_m=Near(10.0, tol=0.2), timeout_s=60)

Every setter returns a :class:`ground.commands.Confirmation` saying how the vehicle confirmed
it (COMMAND_ACK, a requested HEARTBEAT, the echo of a setpoint, NAV_CONTROLLER_OUTPUT) or that
it was sent but cannot be confirmed (a vehicle that does not echo setpoints, as ArduSub); a
refusal raises :class:`ground.errors.CommandDenied`. Waits run in the vehicle's simulated time
(``time_boot_ms``) and are decided on every telemetry sample in order (:mod:`ground.waits`).
After :meth:`Vehicle.pause` (remus-sitl) simulated time moves only when the client steps,
sleeps or waits (:mod:`ground.lockstep`): the same program then gives the same samples and
the same results on any machine, under any load, at any speed-up.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from ground import commands, mission, params, setpoints
from ground.commands import ACKED, Confirmation
from ground.conditions import Check
from ground.connection import REMUS_MAX_RPM, RPM_MAX_READ_S, Connection
from ground.errors import CommandDenied, ConnectError, GroundError, LinkLostError, WaitTimeout
from ground.identity import Kind
from ground.lockstep import DEFAULT_CHUNK_S, DT_MS, LockStep, chunk_steps
from ground.telemetry import Telemetry
from ground.texts import VehicleText
from ground.waits import Decision, LiveSamples, Samples, Wait, wait_all

__all__ = ["REMUS_MAX_RPM", "RPM_MAX_READ_S", "Vehicle"]
ML = mavlink  # the MAVLink 2 dialect, whatever pymavlink's default (MAVLINK20)
#: Metres per degree of latitude, ArduPilot's flat-earth scaling (LOCATION_SCALING_FACTOR).
M_PER_DEG = 0.011131884502145034 * 1e7
_STATE_CONFIRMED = Confirmation(confirmed=True, by="COMMAND_ACK and HEARTBEAT")


def _decided(samples: Samples, compiled: list[tuple[Check, float, float]]) -> list[Decision]:
    """``wait_all`` on a source; a lost link says what the wait was for."""
    try:
        return wait_all(samples, compiled)
    except LinkLostError as exc:
        wanted = " and ".join(check.describe_want() for check, _, _ in compiled)
        raise LinkLostError(f"{exc} while waiting for {wanted}") from None


class Vehicle(Connection):
    """A connected vehicle. Create with :meth:`connect` (or :meth:`listen` + :meth:`wait`)."""

    _lockstep: LockStep | None = None

    def close(self) -> None:
        """Close the link (idempotent); a paused vehicle stays paused."""
        if self._lockstep is not None:
            self._lockstep.close()
            self._lockstep = None
        super().close()

    def __enter__(self) -> Vehicle:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    # -- telemetry and waits -------------------------------------------------------------------

    @property
    def is_lockstep(self) -> bool:
        """Whether simulated time is under this client's control (after :meth:`pause`)."""
        return self._lockstep is not None

    @property
    def telemetry(self) -> Telemetry:
        """The latest telemetry; in lock-step, the telemetry at the program's position."""
        if self._lockstep is not None:
            return self._lockstep.current()
        return self._live()

    @property
    def time_boot_s(self) -> float:
        """The vehicle's simulated time since boot (s), as the latest telemetry says.

        0.0 until the vehicle has said its time: right after connecting to a running vehicle
        its HEARTBEAT may be all that came. :meth:`now_s` reads on to its first timed message.
        """
        return self.telemetry.time_boot_s

    def now_s(self) -> float:
        """The vehicle's time now (s since boot), read on to its first timed message if needed.

        What :meth:`sleep` and a scenario count from. In lock-step the time is known: this
        reads nothing.
        """
        self.wait_until(lambda _: True, timeout_s=0.0, want="the vehicle's time")
        return self.time_boot_s

    def texts(self, start: int = 0) -> list[VehicleText]:
        """What the vehicle said (STATUSTEXT) since connecting, from text number ``start`` on.

        In the order the texts began, long ones joined from their chunks, each with the
        vehicle's time it was heard at (``ground.texts``), also those ahead of a lock-step
        program's position. ``start`` = how many were read before gives only the new ones.
        """
        with self._link.cond:
            return self._link.texts.since(start)

    @property
    def text_count(self) -> int:
        """How many texts the vehicle has said so far (the next one's number)."""
        with self._link.cond:
            return self._link.texts.count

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

        Every telemetry sample is looked at, in order. In lock-step the vehicle is stepped
        only as far as the wait needs (never past ``timeout_s + hold_s``).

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
            LinkLostError: the vehicle went silent (LINK_TIMEOUT_S wall seconds).
        """
        wait = Wait(timeout_s=timeout_s, hold_s=hold_s, fields=fields, predicate=predicate,
                    want=want)  # fmt: skip
        (decided,) = self.wait_all([wait])
        return decided.result()

    def wait_all(self, waits: Sequence[Wait], *, samples: Samples | None = None) -> list[Decision]:
        """Decide several conditions on one reading of the telemetry, all from the same start.

        Each :class:`ground.waits.Wait` is decided as ``wait_until`` alone would decide it
        from that start, however long the others take: "settled by 30 s" fails at 30 s even
        when another wait goes on to 120 s. The start is now, or where ``samples`` (from
        :meth:`samples`, opened earlier) began: so conditions can count from before the
        commands that set them up went out, however long those took. A scenario step's
        checks are read so. The wait ends when every condition is decided (in lock-step the
        vehicle then stands there).

        Returns:
            One :class:`ground.waits.Decision` per wait, in order: ``passed``, the telemetry
            it was decided on (``tel``), when (``at_s``) and, if it failed, the
            ``WaitTimeout`` it would have raised (``error``).

        Raises:
            ValueError: a field name that Telemetry does not have, or nothing to wait for.
            LinkLostError: the vehicle went silent (LINK_TIMEOUT_S wall seconds).
        """
        compiled = [w.compiled() for w in waits]
        if samples is not None:
            return _decided(samples, compiled)
        with self.samples() as now:
            return _decided(now, compiled)

    def samples(self) -> contextlib.AbstractContextManager[Samples]:
        """Every telemetry sample from now on, in order, for a later :meth:`wait_all`.

        Use as a context manager around the commands and the wait. In lock-step it is the
        vehicle's own stepped stream (commands take no simulated time there).

        Raises:
            ConnectError: the vehicle has not connected.
        """
        if self._lockstep is not None:
            return contextlib.nullcontext(self._lockstep)
        if self._link.tracker is None:
            raise ConnectError("wait_until before the vehicle connected")
        return LiveSamples(self._link)

    def sleep(self, duration_s: float) -> Telemetry:
        """Let ``duration_s`` simulated seconds pass, from the vehicle's time now (``now_s``)."""
        return self.sleep_until(self.now_s() + duration_s)

    def sleep_until(self, t_s: float) -> Telemetry:
        """Let simulated time pass until the vehicle's time is ``t_s`` (s since boot).

        In lock-step the vehicle then stands exactly at ``t_s`` (rounded to its 10 ms step),
        so a command sent next takes effect there.
        """
        if self._lockstep is not None:
            self._lockstep.advance_to(round(t_s * 1000 / DT_MS) * DT_MS)
            return self.telemetry
        budget = max(t_s - self.time_boot_s, 0.0) + 1.0
        return self.wait_until(lambda t: t.time_boot_s >= t_s, timeout_s=budget,
                               want=f"t >= {t_s:.2f}")  # fmt: skip

    # -- commands ------------------------------------------------------------------------------

    def command(self, command: int, *params: float, what: str | None = None) -> Confirmation:
        """Send COMMAND_LONG ``command`` (up to 7 params) and require ACCEPTED."""
        commands.command_long(self._ctx(), command, params, what=what or f"command {command}")
        return ACKED

    def arm(self, *, force: bool = False) -> Confirmation:
        """Arm (MAV_CMD_COMPONENT_ARM_DISARM); confirmed once a HEARTBEAT says armed."""
        commands.arm(self._ctx(), armed=True, force=force)
        return self._confirm_state(lambda t: t.armed, "armed")

    def disarm(self, *, force: bool = False) -> Confirmation:
        """Disarm; confirmed once a HEARTBEAT says disarmed."""
        commands.arm(self._ctx(), armed=False, force=force)
        return self._confirm_state(lambda t: not t.armed, "disarmed")

    def set_mode(self, name: str) -> Confirmation:
        """Switch to an ArduSub mode by name (``GUIDED``, ``ALT_HOLD``, ...) and confirm it."""
        number = commands.set_mode(self._ctx(), name)
        return self._confirm_state(lambda t: t.custom_mode == number, f"mode {name.upper()}")

    def set_depth(self, depth_m: float) -> Confirmation:
        """Command a depth (m, positive down) with SET_POSITION_TARGET_GLOBAL_INT."""
        return self._setpoint(setpoints.depth(self._ctx(), depth_m))

    def set_heading(self, heading_deg: float) -> Confirmation:
        """Command a heading (deg from north, clockwise) with MAV_CMD_CONDITION_YAW."""
        commands.set_heading(self._ctx(), heading_deg)
        return ACKED

    def set_yaw_rate(self, yaw_rate_deg_s: float) -> Confirmation:
        """Command a yaw rate (deg/s, + turns to starboard) with SET_POSITION_TARGET_LOCAL_NED."""
        return self._setpoint(setpoints.yaw_rate(self._ctx(), yaw_rate_deg_s))

    def set_pitch(self, pitch_deg: float) -> Confirmation:
        """Command a pitch angle (deg, nose up +) with SET_ATTITUDE_TARGET."""
        tel = self._newest()
        yaw_deg = tel.heading_target_deg if tel.heading_target_deg is not None else tel.heading_deg
        return self._setpoint(setpoints.pitch(self._ctx(), pitch_deg, yaw_deg=yaw_deg or 0.0))

    def set_speed(self, speed_m_s: float) -> Confirmation:
        """Command a speed through the water (m/s) with MAV_CMD_DO_CHANGE_SPEED."""
        commands.set_speed(self._ctx(), speed_m_s)
        return ACKED

    def goto(
        self, lat_deg: float, lon_deg: float, depth_m: float, *,
        speed_m_s: float | None = None, radius_m: float | None = None,
    ) -> Confirmation:  # fmt: skip
        """Go to a point at a depth in GUIDED (MAV_CMD_DO_REPOSITION, as QGC's "go to location").

        remus-sitl flies there by LOS guidance and circles it (``radius_m``, default 15 m):
        a torpedo cannot hover. Watch ``wp_dist_m`` for the distance left. On a vehicle that
        echoes its targets the point is confirmed by POSITION_TARGET_GLOBAL_INT, and
        NAV_CONTROLLER_OUTPUT is asked for too, so ``telemetry`` (and the next wait) starts
        from the new ``wp_dist_m``, not from the 0 of before the goto.

        Args:
            lat_deg: Latitude of the point (deg).
            lon_deg: Longitude (deg).
            depth_m: Depth there (m, positive down).
            speed_m_s: Speed through the water on the way (m/s); None keeps the one in force.
            radius_m: Radius of the circle there (m); None is the vehicle's default.
        """
        ctx = self._ctx()
        commands.goto(ctx, lat_deg, lon_deg, depth_m, speed_m_s=speed_m_s, radius_m=radius_m)
        if not self.echoes_setpoints:
            return ACKED
        echo = commands.request_message(ctx, ML.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT)
        want = (round(lat_deg * 1e7), round(lon_deg * 1e7))
        if (
            echo.type_mask & 0x3
            or abs(echo.lat_int - want[0]) > 1
            or abs(echo.lon_int - want[1]) > 1
        ):
            raise WaitTimeout(f"goto accepted but the echo shows another point: "
                              f"{echo.lat_int * 1e-7:.7f}, {echo.lon_int * 1e-7:.7f}")  # fmt: skip
        commands.request_message(ctx, ML.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT)
        return Confirmation(confirmed=True, by="POSITION_TARGET_GLOBAL_INT")

    def goto_offset(
        self, north_m: float, east_m: float, depth_m: float, *,
        speed_m_s: float | None = None, radius_m: float | None = None,
    ) -> Confirmation:  # fmt: skip
        """``goto`` the point ``north_m`` / ``east_m`` (m) of home, as HOME_POSITION gives it.

        Home is asked for now (REQUEST_MESSAGE); the offset is projected as ArduPilot projects
        one (flat earth about home), so a scenario's point is the same on any home.
        """
        north, east = commands.finite(north_m, "north_m"), commands.finite(east_m, "east_m")
        home = self.request_message(ML.MAVLINK_MSG_ID_HOME_POSITION)
        lat0, lon0 = home.latitude * 1e-7, home.longitude * 1e-7
        lat = lat0 + north / M_PER_DEG
        lon = lon0 + east / (M_PER_DEG * math.cos(math.radians(lat0)))
        return self.goto(lat, lon, depth_m, speed_m_s=speed_m_s, radius_m=radius_m)

    def set_rpm(self, rpm: float) -> Confirmation:
        """Command the propeller directly (rev/min, negative astern, |rpm| <= max_rpm)."""
        try:
            commands.set_rpm(self._ctx(), rpm, max_rpm=self.max_rpm)
        except CommandDenied as exc:
            if self.identity.kind is not Kind.ARDUSUB or exc.reason:
                raise
            why = "ArduSub has no direct propeller command (that route is remus-sitl's): set_speed"
            raise CommandDenied(str(exc), reason=why) from None
        return ACKED

    def upload_mission(self, path: str | Path) -> int:
        """Upload a mission file (QGC WPL 110, or a QGC ``.plan``); return the items sent."""
        return mission.upload(self._ctx(), Path(path))

    def download_mission(self, path: str | Path) -> int:
        """Download the vehicle's mission to a file (``.plan``: a QGC plan); return the count."""
        return mission.download(self._ctx(), Path(path))

    def start_mission(self) -> Confirmation:
        """Start the uploaded mission (MAV_CMD_MISSION_START); confirmed once it is in AUTO."""
        commands.command_long(self._ctx(), ML.MAV_CMD_MISSION_START, (0, 0), what="mission start")
        return self._confirm_state(lambda t: t.mode == "AUTO", "mode AUTO")

    # -- parameters and lock-step ----------------------------------------------------------------

    def get_param(self, name: str) -> float:
        """A parameter's value (e.g. ``NDI_DEP_K1``); GroundError if the vehicle does not say."""
        return params.get_param(self._ctx(), name)

    def set_param(self, name: str, value: float) -> float:
        """Set a parameter; returns the echoed value, CommandDenied if the vehicle kept another."""
        return params.set_param(self._ctx(), name, value)

    def request_message(self, msgid: int) -> Any:
        """Ask for one message now (MAV_CMD_REQUEST_MESSAGE) and return it (also folded in).

        Raises:
            CommandDenied: refused (e.g. UNSUPPORTED) or not answered within the ACK timeout.
        """
        return commands.request_message(self._ctx(), msgid)

    def sim_time_s(self) -> float:
        """The vehicle's time now (s), asked for (REQUEST_MESSAGE SYSTEM_TIME), not streamed."""
        return params.sim_time_s(self._ctx())

    def pause(self, *, chunk_s: float = DEFAULT_CHUNK_S) -> None:
        """Stop simulated time (remus-sitl's SIM_PAUSE) and take control of it (lock-step).

        From now on time moves only in :meth:`step`, :meth:`sleep`, :meth:`sleep_until` and
        :meth:`wait_until`, by SIM_STEP chunks of at most ``chunk_s`` simulated seconds;
        commands take effect at the step where the vehicle stands.

        Raises:
            GroundError: the vehicle cannot be paused (not remus-sitl).
        """
        if not self.identity.steppable:
            kind = self.identity.kind.value
            raise GroundError(f"pause() needs remus-sitl (SIM_PAUSE); this is {kind}")
        steps = chunk_steps(chunk_s)
        self.set_param("SIM_PAUSE", 1)
        if self._lockstep is None:
            self._lockstep = LockStep(self._ctx(), max_rpm=self.max_rpm, chunk_s=chunk_s)
        self._lockstep.chunk_steps = steps

    def resume(self) -> None:
        """Let simulated time run again (SIM_PAUSE = 0): free-running, timing-dependent."""
        self.set_param("SIM_PAUSE", 0)
        if self._lockstep is not None:
            self._lockstep.close()
            self._lockstep = None

    def step(self, steps: int) -> float:
        """While paused, run exactly ``steps`` physics steps (SIM_STEP) and read their telemetry.

        Returns:
            The vehicle's time (s) once the steps have run.
        """
        if self._lockstep is None:
            raise GroundError("step() needs a paused vehicle: call pause() first")
        end = self._lockstep.vehicle_ms + int(steps) * DT_MS
        self._lockstep.advance_to(end)
        return end / 1000.0

    # -- confirmation helpers -------------------------------------------------------------------

    def _ctx(self) -> commands.Context:
        if self._lockstep is not None:  # whatever is sent lands at the vehicle's time
            self._lockstep.catch_up()
        return super()._ctx()

    def _newest(self) -> Telemetry:
        return self._lockstep.latest() if self._lockstep is not None else self._live()

    def _setpoint(self, sp: setpoints.Setpoint) -> Confirmation:
        ctx = self._ctx()
        if self.echoes_setpoints:
            return setpoints.confirm_by_request(ctx, sp)
        if self.echoes_setpoints is False:
            return setpoints.confirm_without_echo(ctx, sp, live=self._live, kind=self.identity.kind)
        confirmation, echoed = setpoints.confirm_by_watching(ctx, sp, live=self._live, echoes=None)
        if echoed or not confirmation.confirmed:  # learnt from the first setpoint
            self.echoes_setpoints = echoed
        return confirmation

    def _confirm_state(self, done: Callable[[Telemetry], bool], what: str) -> Confirmation:
        """After an accepted command: ask for a HEARTBEAT (nothing streams while paused)."""
        if self._lockstep is not None:
            tel = self._lockstep.refresh_mode()
        else:
            tel = self._heartbeat_now(done)
        if not done(tel):
            raise WaitTimeout(
                f"want {what} got {tel.mode} {'armed' if tel.armed else 'disarmed'} "
                f"at t={tel.time_boot_s:.2f} s (command was accepted)"
            )
        return _STATE_CONFIRMED

    def _heartbeat_now(self, done: Callable[[Telemetry], bool]) -> Telemetry:
        ctx = self._ctx()
        with self._link.subscribe({"HEARTBEAT"}) as sub:
            with contextlib.suppress(CommandDenied):  # not every vehicle answers requests
                commands.request_message(ctx, ML.MAVLINK_MSG_ID_HEARTBEAT)
            if not done(self._live()):  # a vehicle may show the change a little later
                sub.wait_for(lambda _: done(self._live()), ctx.ack_timeout_s)
        return self._live()
