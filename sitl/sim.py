"""The simulated vehicle: plant + autopilot + mode logic stepped on one clock, k * dt.

``Sim.step()`` is one physics step: inputs that arrived (scripted ones first, then the
network) are applied at the step boundary, the autopilot runs (every ``autopilot_divisor``
steps), the plant is integrated, the step is recorded and due telemetry is sent. Nothing here
sleeps; pacing and the wall-clock heartbeat floor belong to ``sitl.loop``.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

import autopilot as ap
from autopilot.types import PitchMode, SpeedMode, YawMode
from sitl.link import LinkSet
from sitl.mission import GeoPoint, geo_to_ned
from sitl.mission_auto import AutoRunner
from sitl.mission_protocol import MissionProtocol
from sitl.plant import PlantFault, VehicleModel
from sitl.recording import mission_path  # i20: the planned path for the recording (no rerun)
from sitl.telemetry import (
    ENCODERS,
    MAV_STATE_ACTIVE,
    MAV_STATE_CRITICAL,
    MAV_STATE_STANDBY,
    Home,
    Snapshot,
    Targets,
    home_position,
    lat_lon_e7,
    ned_velocity,
)
from sitl.vehicle import Limits, Mode, Vehicle

log = logging.getLogger(__name__)

SEV_CRITICAL, SEV_WARNING, SEV_NOTICE, SEV_INFO = 2, 4, 5, 6
#: Same-key STATUSTEXTs (ignored setpoints) at most this often, wall time (s).
TEXT_REPEAT_S = 2.0
STATUSTEXT_LEN = 50


@dataclass(frozen=True, slots=True, kw_only=True)
class SimConfig:
    """Run settings.

    Attributes:
        home: Home at the water surface (also the NED origin).
        sysid, compid: Own MAVLink ids.
        dt: Physics step (s).
        autopilot_divisor: Autopilot every N physics steps.
        boot_unix_s: Unix time of boot; SYSTEM_TIME.time_unix_usec = boot + sim time.
        speedup: Wall-clock pacing (1 real time, math.inf as fast as possible); live copy
            in ``Sim.speedup`` (parameter SIM_SPEEDUP).
        paused: Start with simulated time stopped (lock-step: the SIM_STEP parameter
            advances it by a number of steps; SIM_PAUSE = 0 lets it run).
    """

    home: Home
    sysid: int = 1
    compid: int = 1
    dt: float = 0.01
    autopilot_divisor: int = 1
    boot_unix_s: float = 0.0
    speedup: float = 1.0
    paused: bool = False


class Sim:
    """One vehicle."""

    def __init__(
        self, config: SimConfig, *, model: VehicleModel, gains: ap.Gains, links: LinkSet,
        recorder: Any, script: Sequence[tuple[int, Any]] = (),
    ) -> None:  # fmt: skip
        from sitl.handlers import Handlers  # circular: handlers take a Sim
        from sitl.paramdefs import build_params

        self.cfg, self.dt, self.k = config, config.dt, 0
        self.model = model
        self.gains = gains.replace(fin_max=model.params.fin_max)
        self.origin = config.home  # NED origin and surface datum (fixed)
        self.home = config.home  # HOME_POSITION and mission item 0 (DO_SET_HOME moves it)
        self.s = model.initial_state(heading_rad=config.home.heading)
        self.ap_state = ap.initial_state(self.s)
        self.cmd = ap.ActuatorCommand(delta_s=0.0, delta_r=0.0, n=0.0)
        self._zero_cmd = self.cmd
        self.vehicle = Vehicle(self.limits())
        self._sp = self.vehicle.setpoint(self.s, config.dt)
        self.links, self.recorder = links, recorder
        self.sysid, self.compid = config.sysid, config.compid
        self.missions = MissionProtocol(
            sysid=self.sysid, compid=self.compid, max_depth_m=self.limits().depth_max,
            home=GeoPoint(lat_deg=self.home.lat_deg, lon_deg=self.home.lon_deg,
                          alt_m=self.home.alt_m),
            max_speed_m_s=self.limits().speed_max,
        )  # fmt: skip
        self.speedup = config.speedup  # SIM_SPEEDUP changes it live
        self.paused = config.paused  # SIM_PAUSE
        self.step_budget = 0  # steps still to run while paused (SIM_STEP)
        self.rtf = 0.0
        self.wall_now = time.monotonic()
        self.last_heartbeat_wall = -math.inf
        self.last_gcs_heartbeat_wall: float | None = None
        self.last_gcs_heartbeat_t: float | None = None
        self.faults = 0
        self._script = sorted(script, key=lambda e: e[0])
        self._script_i = 0
        self._script_link = links.new_link(None, None)
        self._texts: dict[str, float] = {}
        self._text_id = 0
        self._encoders = dict(ENCODERS)
        self._encoders[42] = lambda sn: self.missions.mission_current_message()
        self.handlers = Handlers(self)
        self.params = build_params(self)
        self.auto = AutoRunner(self)
        self._recorded_mission = self.missions.version  # i20: mission drawn in the recording

    # ----------------------------------------------------------------- configuration
    def limits(self) -> Limits:
        """Target limits from the vehicle and the gains."""
        g, p = self.gains, self.model.params
        return Limits(
            depth_max=min(p.max_depth, g.depth_max), pitch_max=g.pitch_max,
            yaw_rate_max=g.yaw_rate_max, fin_max=p.fin_max, rpm_max=min(p.max_rpm, g.rpm_max),
            speed_max=min(g.speed_max, self.model.speed_for_rpm(p.max_rpm)),
        )  # fmt: skip

    def set_gains(self, gains: ap.Gains) -> None:
        """Use new gains from the next step on (parameter sets)."""
        self.gains = gains.replace(fin_max=self.model.params.fin_max)
        self.vehicle.limits = self.limits()

    @property
    def t(self) -> float:
        """Simulated time (s) = k * dt."""
        return self.k * self.dt

    # ----------------------------------------------------------------- the step
    @property
    def runnable(self) -> bool:
        """Whether simulated time may advance now (not paused, or SIM_STEP steps left)."""
        return not self.paused or self.step_budget > 0

    def service(self) -> None:
        """Answer the network without advancing simulated time (while paused).

        Messages are handled at once: with time stopped at the boundary of step k they take
        effect exactly at step k, whatever the wall clock did in between (lock-step).
        """
        for link, msg in self.links.poll():
            self.handlers.handle(link, msg)

    def step(self) -> None:
        """One physics step (inputs at the boundary, autopilot, plant, record, telemetry)."""
        k = self.k
        script = self._script
        while self._script_i < len(script) and script[self._script_i][0] <= k:
            self.handlers.handle(self._script_link, script[self._script_i][1])
            self._script_i += 1
        for link, msg in self.links.poll():
            self.handlers.handle(link, msg)
        if self.missions.version != self._recorded_mission:  # i20: an upload completed: draw it
            self._recorded_mission = self.missions.version
            path = mission_path(self.missions.items)
            self.recorder.mission(self.t, path.points_ned, path.labels)
        self.auto.update(k)
        vehicle, s = self.vehicle, self.s
        sp = self._sp = vehicle.setpoint(s, self.dt)
        try:  # the autopilot's inversion evaluates the model too, so it can fault as well
            if not vehicle.armed:
                self.cmd = self._zero_cmd
            elif k % self.cfg.autopilot_divisor == 0:
                self.cmd, self.ap_state = ap.step(
                    self.ap_state, measurement=s, setpoint=sp, gains=self.gains,
                    model=self.model, dt=self.dt * self.cfg.autopilot_divisor,
                )  # fmt: skip
            cmd = self.cmd
            self.s = self.model.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), self.dt)
        except PlantFault as exc:
            self._fault(exc)
        cmd = self.cmd
        self.k = k + 1
        if self.paused and self.step_budget > 0:
            self.step_budget -= 1
        if self.k % 10 == 0:
            # Transfer retries and timeouts wait for a remote peer: wall time, not sim time
            # (at --speedup max one simulated second is a few ms and would flood the client).
            for reply in self.missions.poll(self.wall_now):
                self.handlers.send_mission(reply)
        self._telemetry()
        # Recorded after the telemetry went out: the recorder's periodic flush (a few ms) then
        # falls in the loop's slack before the next step instead of delaying this step's sends.
        self.recorder.record(self.k * self.dt, state=self.s, command=cmd, setpoint=sp,
                             ap_state=self.ap_state, mode=vehicle.mode.name,
                             armed=vehicle.armed)  # fmt: skip

    def _fault(self, exc: PlantFault) -> None:
        """Plant fault: reset floating at the surface where it was, disarmed, SURFACE mode."""
        self.faults += 1
        old = self.s
        psi = float(old[11]) if math.isfinite(old[11]) else 0.0
        s = self.model.initial_state(heading_rad=psi)
        s[6:8] = [v if math.isfinite(v) else 0.0 for v in (float(old[6]), float(old[7]))]
        self.s = s
        self.vehicle.armed = False
        self.vehicle.set_mode(Mode.SURFACE, s)
        self.ap_state = ap.initial_state(s)
        self.cmd = self._zero_cmd
        log.error("plant fault at t=%.2f s: %s", self.t, exc)
        self.statustext(f"Plant fault: {exc}", SEV_CRITICAL)
        self.statustext("Disarmed, reset floating at the surface", SEV_CRITICAL)

    # ----------------------------------------------------------------- telemetry
    def _telemetry(self) -> None:
        k = self.k
        work = [(link, ids) for link in self.links.links if (ids := link.streams.due(k))]
        if not work:
            return
        sn = self.snapshot()
        cache: dict[int, Any] = {}
        enc = self._encoders
        for link, ids in work:
            for m in ids:
                msg = cache[m] if m in cache else cache.setdefault(m, enc[m](sn))
                if msg is not None:
                    link.send(msg)
        if 0 in cache:
            self.last_heartbeat_wall = self.wall_now

    def snapshot(self) -> Snapshot:
        """Telemetry view of the current step."""
        s, sp, st = self.s, self._sp, self.ap_state
        manual_pitch = sp.pitch_mode is PitchMode.MANUAL
        targets = Targets(
            depth=sp.depth if sp.pitch_mode is PitchMode.DEPTH else None,
            pitch=None if manual_pitch else (st.theta_d if self.vehicle.armed else sp.pitch),
            heading=sp.heading if sp.yaw_mode is YawMode.HEADING else None,
            yaw_rate=sp.yaw_rate if sp.yaw_mode is YawMode.YAW_RATE else None,
            speed=sp.speed if sp.speed_mode is SpeedMode.SPEED else None,
            rpm=self.cmd.n,
        )  # fmt: skip
        lat, lon = lat_lon_e7(self.origin, float(s[6]), float(s[7]))
        status = MAV_STATE_ACTIVE if self.vehicle.armed else MAV_STATE_STANDBY
        if self.handlers.failsafe_active:
            status = MAV_STATE_CRITICAL
        p = self.model.params
        ms = round(self.k * self.dt * 1000.0)
        return Snapshot(
            time_boot_ms=ms, unix_usec=round(self.cfg.boot_unix_s * 1e6) + ms * 1000, state=s,
            v_ned=ned_velocity(s), lat_e7=lat, lon_e7=lon, home=self.home,
            cmd=(self.cmd.delta_s, self.cmd.delta_r, self.cmd.n), fin_max=p.fin_max,
            rpm_max=p.max_rpm, rho_g=p.rho * p.g, mode=int(self.vehicle.mode),
            base_mode=self.vehicle.base_mode, system_status=status, targets=targets,
            rtf=self.rtf, auto=self.auto.target(self.origin), home_ned=self._home_ned(),
        )  # fmt: skip

    def _home_ned(self) -> tuple[float, float]:
        h, o = self.home, self.origin
        if (h.lat_deg, h.lon_deg) == (o.lat_deg, o.lon_deg):
            return (0.0, 0.0)
        p = geo_to_ned(h.lat_deg, h.lon_deg, origin=GeoPoint(lat_deg=o.lat_deg, lon_deg=o.lon_deg))
        return (p.north, p.east)

    def set_home(self, lat_deg: float, lon_deg: float) -> None:
        """DO_SET_HOME: move home (the surface altitude stays); HOME_POSITION to every link."""
        self.home = replace(self.home, lat_deg=lat_deg, lon_deg=lon_deg)
        self.missions.set_home(GeoPoint(lat_deg=lat_deg, lon_deg=lon_deg, alt_m=self.home.alt_m))
        self.links.broadcast(home_position(self.snapshot()))
        self.statustext(f"Home set to {lat_deg:.7f}, {lon_deg:.7f}")

    def message_now(self, msgid: int) -> Any:
        """One message as it would be streamed now (REQUEST_MESSAGE); None if there is none."""
        enc = self._encoders.get(msgid)
        return enc(self.snapshot()) if enc is not None else None

    def send_heartbeat(self) -> None:
        """HEARTBEAT on every link now (the loop's wall-clock floor)."""
        self.links.broadcast(self._encoders[0](self.snapshot()))
        self.last_heartbeat_wall = self.wall_now

    def statustext(self, text: str, severity: int = SEV_INFO, *, key: str | None = None) -> None:
        """STATUSTEXT on every link (chunked if long); with a key, rate-limited in wall time."""
        if key is not None:
            last = self._texts.get(key)
            if last is not None and self.wall_now - last < TEXT_REPEAT_S:
                return
            self._texts[key] = self.wall_now
        log.log(logging.WARNING if severity <= SEV_WARNING else logging.INFO, "%s", text)
        self.recorder.event(self.t, text, level="WARN" if severity <= SEV_WARNING else "INFO")
        data = text.encode("utf-8", "replace")
        chunks = [data[i : i + STATUSTEXT_LEN] for i in range(0, len(data), STATUSTEXT_LEN)]
        self._text_id = (self._text_id % 65535) + 1
        text_id = self._text_id if len(chunks) > 1 else 0
        for seq, chunk in enumerate(chunks):
            self.links.broadcast(mavlink.MAVLink_statustext_message(severity, chunk, text_id, seq))

    def close(self) -> None:
        """Close the recording and the sockets (idempotent)."""
        try:
            self.recorder.close()
        finally:
            self.links.close()
