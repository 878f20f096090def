"""The MAVLink vehicle: the simulation core behind ArduSub's MAVLink surface.

``MavlinkVehicle.step()`` is one physics step as a client sees it: scripted messages first,
then the network's, are applied at the step boundary (through the dispatcher, as typed core
commands), the core steps (``sitl.core.Simulation``), the events it reports go out (STATUSTEXT,
MISSION_ITEM_REACHED, MISSION_CURRENT, HOME_POSITION), the mission protocol's timers run and
the telemetry due at this step is sent. Nothing here sleeps or reads a clock: the loop
(``sitl.loop``) owns pacing and sets ``wall_now``.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl import __version__
from sitl.core import KeptSteps, Simulation
from sitl.mavlink.addressing import Ids
from sitl.mavlink.dispatch import Dispatcher
from sitl.mavlink.encoders import ENCODERS, Encoded
from sitl.mavlink.framing import Values, message
from sitl.mavlink.gcs_watch import GcsWatch
from sitl.mavlink.link import Link, LinkSet
from sitl.mavlink.live_snapshot import LiveSnapshot
from sitl.mavlink.mission_protocol import MissionProtocol
from sitl.mavlink.param_store import ParamStore
from sitl.mavlink.paramdefs import build_params
from sitl.mavlink.pilot_telemetry import DEFAULT_SERVO_FUNCTIONS
from sitl.mavlink.snapshot import Snapshot
from sitl.mavlink.state_telemetry import ALL as ALL_STATE_MESSAGES
from sitl.mavlink.state_telemetry import BITS as STATE_BITS
from sitl.mavlink.state_telemetry import (
    STATUS_MASK,
    StateFramer,
    framed_bits,
    servo_outputs,
    status_inputs,
)
from sitl.mavlink.state_telemetry import inputs as state_inputs
from sitl.mavlink.status_values import U_T_PITCH
from sitl.mavlink.statustext import StatusTexts
from sitl.pacing import Pacing
from sitl.vehicle import (
    Event,
    Fault,
    HomeMoved,
    ItemReached,
    MissionCurrent,
    Notice,
)  # fmt: skip

log = logging.getLogger(__name__)

#: One link's telemetry of one step, encoded: (link, compiled mask, the compiled framer's
#: inputs or None, the other messages' wire values).
Pending = tuple[Link, int, tuple[Any, ...] | None, list[tuple[int, Values]]]

#: How often the mission protocol's retry timers run (s of simulated time).
MISSION_POLL_S = 0.1
#: At --speedup max, the most steps ``sitl.loop`` runs as one block (``step``: events, a
#: scripted message or a lock-step budget end blocks sooner; the telemetry due inside one is
#: sent at its end); the network is read at the first block boundary this many steps or more
#: after the last read, so a command waits for one to two blocks (1-2 s of simulated time at
#: the default 100 Hz, about a millisecond of wall time; lock-step for exact instants). Each
#: block costs the vehicle a few tens of microseconds besides its steps: the longer the
#: block, the closer the SITL runs to its core.
MAX_BLOCK_STEPS = 100
#: Sets of due ids ``MavlinkVehicle._split`` keeps (a client's odd rates could make many),
#: and links ``_kept_plan`` keeps plans for.
MAX_SPLITS = 256
#: Messages framed in Python that send nothing all through a steady block in still water
#: when they send nothing at its start: FENCE_STATUS (no fence on: only a parameter turns one
#: on, between steps) and DISTANCE_SENSOR (a seafloor lock, only in an ocean).
SILENT_IN_BLOCKS = frozenset({mavlink.MAVLINK_MSG_ID_FENCE_STATUS,
                              mavlink.MAVLINK_MSG_ID_DISTANCE_SENSOR})  # fmt: skip
#: How a block of kept steps frames one link's telemetry (``MavlinkVehicle._kept_plan``):
#: its cohorts' intervals and slot masks, and the Python-framed ids that must send nothing.
KeptPlan = tuple[np.ndarray, np.ndarray, tuple[int, ...]]


class MavlinkVehicle:
    """One simulated vehicle on MAVLink: a core ``Simulation`` and its links."""

    def __init__(
        self, sim: Simulation, *, links: LinkSet, ids: Ids, pacing: Pacing,
        boot_unix_s: float = 0.0, script: Sequence[tuple[int, Any]] = (),
        store: ParamStore | None = None,
    ) -> None:  # fmt: skip
        self.sim, self.links, self.ids, self.pacing = sim, links, ids, pacing
        #: The parameter file (None: nothing is kept between runs).
        self.store = store if store is not None else ParamStore(None)
        self.boot_unix_s = boot_unix_s
        self.wall_now = 0.0  # set by the loop before each step
        self.rtf = 0.0  # achieved real-time factor, measured by the loop
        self.last_heartbeat_wall = -math.inf
        #: When the ground station was last heard (the GCS failsafe, ``gcs_watch``).
        self.gcs = GcsWatch()
        #: SERVO1..8_FUNCTION: what each output of SERVO_OUTPUT_RAW carries.
        self.servo_functions = list(DEFAULT_SERVO_FUNCTIONS)
        limits = sim.logic.limits
        self.missions = MissionProtocol(ids=ids, max_depth_m=limits.depth_max, home=sim.home,
                                        max_speed_m_s=limits.speed_max,
                                        running=lambda: sim.mission_running)  # fmt: skip
        self.params = build_params(sim=sim, ids=ids, links=links, pacing=pacing,
                                   servo_functions=self.servo_functions)  # fmt: skip
        self.dispatch = Dispatcher(
            sim, ids=ids, links=links, params=self.params, missions=self.missions,
            message_now=self.message_now, on_gcs_heartbeat=self._gcs_heartbeat,
            flush=self._send_events, save_params=self.save_params, reboot=self.reboot,
        )  # fmt: skip
        self._texts = StatusTexts()
        self._script = sorted(script, key=lambda e: e[0])
        self._script_i = 0
        self._script_link = links.new_link(None, None)
        self._mission_poll = max(1, round(MISSION_POLL_S / sim.dt))
        self._read_k = -(1 << 62)  # the step the network was last read at (blocks)
        self._state_framer = StateFramer()
        #: The messages this vehicle frames compiled (id -> ``mask`` bit; ``framed_bits``).
        self._state_bits = framed_bits(sim, STATE_BITS)
        #: Due ids -> how a link sends them (``_split``).
        self._splits: dict[tuple[bool, tuple[int, ...]], tuple[int, tuple[int, ...], bool]] = {}
        self._servo_of: list[int] = []  # the SERVOn_FUNCTIONs _servo_array holds
        self._servo_array = servo_outputs(self._servo_of)
        #: The steps of a block whose telemetry is framed at its end (``_kept_block``).
        self._keep = KeptSteps()
        #: Link -> (its streams' version, whether it sends raw frames, its ``KeptPlan``).
        self._kept_plans: dict[Link, tuple[int, bool, KeptPlan | None]] = {}

    def warm_up(self) -> None:
        """Load (or compile) every kernel a step and its telemetry run, before the first HEARTBEAT.

        ``Simulation.warm_up``, then the compiled framer of the default streams once
        (its output dropped; no sequence number is used).
        """
        self.sim.warm_up()
        inputs = state_inputs(self.sim, 0, 0, self._servo_outputs())
        self._state_framer.frames(ALL_STATE_MESSAGES, inputs, 0, 0, 0)
        no = np.zeros(0, dtype=np.int64)
        self._state_framer.kept(self._keep, 0, (no, no), np.array(inputs[2:17]),
                                status_inputs(LiveSnapshot(self)), live_pitch=False,
                                dt=self.sim.dt, unix0_us=0.0, servo=self._servo_outputs(),
                                coeffs=self.sim.model.coeffs, seq=0, sysid=0,
                                compid=0)  # fmt: skip

    def _servo_outputs(self) -> np.ndarray:
        """SERVO1..8_FUNCTION for the compiled framer (a new array when a parameter changed)."""
        if self._servo_of != self.servo_functions:
            self._servo_of = list(self.servo_functions)
            self._servo_array = servo_outputs(self._servo_of)
        return self._servo_array

    @property
    def dt(self) -> float:
        """Physics step (s)."""
        return self.sim.dt

    @property
    def k(self) -> int:
        """Step count."""
        return self.sim.k

    @property
    def t(self) -> float:
        """Simulated time (s) = k * dt."""
        return self.sim.t

    # ----------------------------------------------------------------- inputs
    def _handle(self, link: Any, msg: Any) -> None:
        self.dispatch.wall_now = self.wall_now
        self.dispatch.handle(link, msg)
        self._send_events()

    def service(self) -> None:
        """Answer the network without advancing simulated time (while paused).

        Messages are handled at once: with time stopped at the boundary of step k they take
        effect exactly at step k, whatever the wall clock did in between (lock-step).
        """
        for link, msg in self.links.poll():
            self._handle(link, msg)

    def step(self, max_steps: int = 1) -> int:
        """Physics steps as a client sees them: inputs at the boundary, the core, events, telemetry.

        Up to ``max_steps`` steps run as one block when nothing happens in between that
        could change them: the block ends before the next scripted message, at a
        mission-protocol poll (while an upload is in progress), after a step with events and
        at the end of a lock-step budget. Telemetry due at a step inside the block is encoded
        at that step (its values, or the compiled framer's inputs) and sent at the block's
        end, before anything else the block sends (``_run_block``). So every message has the
        content of its simulated instant and goes out in the same order, with the same
        sequence numbers, as with single steps; only later in wall time, by at most a block
        (a millisecond at ``--speedup max``), and the network is read less often: at the
        first block boundary ``max_steps`` steps or more after the last read (``sitl.loop``
        runs blocks only at ``--speedup max``, where a read costs more than a block of steps).

        Returns:
            Steps run (at least one).
        """
        k, script = self.sim.k, self._script
        while self._script_i < len(script) and script[self._script_i][0] <= k:
            self._handle(self._script_link, script[self._script_i][1])
            self._script_i += 1
        if max_steps <= 1 or k - self._read_k >= max_steps:
            self._read_k = k
            for link, msg in self.links.poll():
                self._handle(link, msg)
        n = self._block(k, max_steps)
        self._send_events(self.sim.step() if n == 1 else self._run_block(k + n))
        ran = self.sim.k - k
        self.pacing.stepped(ran)
        if self.sim.k % self._mission_poll == 0 and self.missions.is_busy:
            # Transfer retries and timeouts wait for a remote peer: wall time, not sim time
            # (at --speedup max one simulated second is a few ms and would flood the client).
            self.dispatch.poll_missions(self.wall_now)
            self._send_events()
        self._telemetry()
        return ran

    def _block(self, k: int, max_steps: int) -> int:
        """Steps from k that may run as one block (see ``step``)."""
        if max_steps <= 1:
            return 1
        n = min(max_steps, self.pacing.steps_allowed(max_steps))
        if self.missions.is_busy:
            poll = self._mission_poll
            n = min(n, poll - k % poll)
        if self._script_i < len(self._script):
            n = min(n, self._script[self._script_i][0] - k)
        return max(n, 1)

    def _run_block(self, end: int) -> list[Event]:
        """The steps to ``end`` (``_block``), or to the first step with events; its events.

        At each step in between with telemetry due, it is encoded there
        (``_encode_telemetry``: the wire values, and the compiled framer's inputs); at the
        end it is sent, in order, before the block's events and the telemetry of its last
        step.
        """
        sim, links = self.sim, self.links.links
        pending: list[Pending] = []
        while True:
            kept = self._kept_block(end, pending)
            if kept is not None:  # steps run, their telemetry sent; the last step's is not
                events = kept
                if events or sim.k >= end:
                    break
                pending += self._encode_telemetry()
                continue
            now = sim.k
            due = end
            for link in links:
                due = min(due, link.streams.next_due)
            due = max(due, now + 1)  # a message already due (a new rate) goes at the next step
            events = sim.step_until_event(due - now)
            if events or sim.k >= end:
                break
            pending += self._encode_telemetry()  # k == due: no events, so every step ran
        if pending:
            self._send_telemetry(pending)
        return events

    def _kept_block(self, end: int, pending: list[Pending]) -> list[Event] | None:
        """A steady block towards ``end`` whose telemetry is framed from its kept steps.

        Where every link's telemetry can be: in still water, no guidance running (its
        figures change every step), each connected link sending raw frames, its streams
        phase-locked and all its messages framed compiled (``_kept_plan``). The core runs
        one steady block and keeps its steps (``Simulation.step_kept``); the telemetry due
        at each step is framed from them in one compiled call per link
        (``StateFramer.kept``), the same bytes and sequence numbers as encoding it at each
        step (``_encode_telemetry``), after what ``pending`` holds (sent first). The last
        step's telemetry is left to the caller (encoded at the step, as for any block's last
        step) where something must go before it: the step's events, its 10 Hz checks run in
        Python, or a mission transfer's poll.

        Returns:
            The block's events, or None when no such block ran (nothing ran).
        """
        sim = self.sim
        now = sim.k
        if end - now < 2 or sim.ocean_run is not None or sim.auto_reference() is not None:
            return None
        plans: list[tuple[Link, KeptPlan]] = []
        silent: set[int] = set()
        for link in self.links.links:
            if link.endpoint is None or link.peer is None:
                continue  # nothing goes out on it: its streams only move on
            plan = self._kept_plan(link)
            if plan is None or link.streams.locked_after(now) is None:
                return None
            plans.append((link, plan))
            silent.update(plan[2])
        sn = LiveSnapshot(self)
        status = status_inputs(sn)
        if any(ENCODERS[m](sn) is not None for m in silent):
            return None
        servo = self._servo_outputs()
        inputs = state_inputs(sim, sn.time_boot_ms, sn.unix_usec, servo, status)
        keep = self._keep
        events = sim.step_kept(end - now, keep)
        if events is None:
            return None
        last = sim.k
        # The last step's telemetry too, unless what follows it must go first: its events,
        # its checks run in Python (the pack may have moved on), a mission transfer's poll.
        whole = not events and not keep.checked and not self.missions.is_busy
        n = last - now if whole else last - now - 1
        if n > 0 and plans:
            if pending:
                self._send_telemetry(pending)
                pending.clear()
            v, u, framer, ids = np.array(inputs[2:17]), inputs[19], self._state_framer, self.ids
            live_pitch = keep.armed and not math.isnan(u[U_T_PITCH])
            unix0 = float(round(self.boot_unix_s * 1e6))
            for link, plan in plans:
                parts = framer.kept(keep, n, (plan[0], plan[1]), v, u, live_pitch=live_pitch,
                                    dt=sim.dt, unix0_us=unix0, servo=servo,
                                    coeffs=sim.model.coeffs, seq=link.mav.seq,
                                    sysid=ids.sysid, compid=ids.compid)  # fmt: skip
                link.send_framed(parts, framer.count)
        beat, framed = mavlink.MAVLINK_MSG_ID_HEARTBEAT, now + 1 + n  # the first not framed
        if any(link.streams.next_step(beat) < framed for link in self.links.links):
            self.last_heartbeat_wall = self.wall_now
        for link in self.links.links:
            link.streams.skip_to(framed)
        return events

    def _kept_plan(self, link: Link) -> KeptPlan | None:
        """How kept steps frame a link's telemetry (``KeptPlan``), kept per streams version.

        None where they cannot: a link that does not send raw frames (signing), or a message
        on it neither framed compiled nor ``SILENT_IN_BLOCKS``.
        """
        streams, raw = link.streams, link.sends_raw_frames
        got = self._kept_plans.get(link)
        if got is not None and got[0] == streams.version and got[1] == raw:
            return got[2]
        plan: KeptPlan | None = None
        if raw:
            bits, ivs, cms, python = self._state_bits, [], [], set()
            for iv, ids in streams.cohorts:
                mask = 0
                for m in ids:
                    if m in bits:
                        mask |= bits[m]
                    else:
                        python.add(m)
                ivs.append(iv)
                cms.append(mask)
            if python <= SILENT_IN_BLOCKS:
                plan = (np.array(ivs, dtype=np.int64), np.array(cms, dtype=np.int64),
                        tuple(sorted(python)))  # fmt: skip
        if len(self._kept_plans) >= MAX_SPLITS:  # links come and go with their clients
            self._kept_plans.clear()
        self._kept_plans[link] = (streams.version, raw, plan)
        return plan

    def _split(self, raw: bool, ids: list[int]) -> tuple[int, tuple[int, ...], bool]:
        """Due ids on a link: (the compiled ``mask``, the other ids in order, HEARTBEAT there).

        Raw: the link ``sends_raw_frames`` (else nothing is compiled). Kept per set of ids.
        """
        key = (raw, tuple(ids))
        got = self._splits.get(key)
        if got is None:
            bits, mask, others = self._state_bits, 0, []
            for m in ids:
                if raw and m in bits:
                    mask |= bits[m]
                else:
                    others.append(m)
            if len(self._splits) >= MAX_SPLITS:
                self._splits.clear()
            got = self._splits[key] = (mask, tuple(others),
                                       mavlink.MAVLINK_MSG_ID_HEARTBEAT in ids)  # fmt: skip
        return got

    # ----------------------------------------------------------------- outputs
    def _send_events(self, events: list[Event] | None = None) -> None:
        """What the core reported (``events``, else its outbox), as MAVLink."""
        for ev in self.sim.take_events() if events is None else events:
            if isinstance(ev, Notice):
                for msg in self._texts.encode(ev.text, int(ev.severity)):
                    self.links.broadcast(msg)
            elif isinstance(ev, ItemReached):
                self.links.broadcast(mavlink.MAVLink_mission_item_reached_message(ev.seq))
            elif isinstance(ev, MissionCurrent):
                self.links.broadcast(self.message_now(mavlink.MAVLINK_MSG_ID_MISSION_CURRENT))
            elif isinstance(ev, HomeMoved):
                self.missions.set_home(ev.home)
                self.links.broadcast(self.message_now(mavlink.MAVLINK_MSG_ID_HOME_POSITION))
            elif isinstance(ev, Fault):
                pass  # its notices follow

    def _telemetry(self) -> None:
        """What is due at this step on each link, encoded once, one batch of datagrams a link."""
        self._send_telemetry(self._encode_telemetry())

    def _encode_telemetry(self) -> list[Pending]:
        """What is due at this step on each link, encoded now (``_send_telemetry`` sends it).

        On a link that ``sends_raw_frames``, the compiled messages (``state_telemetry``)
        are taken as the compiled framer's inputs (a copy of the state) and a mask; the others
        as wire values from the Python encoders (every message of a signed link too), each
        message encoded once for all links.
        """
        k = self.sim.k
        work = [(link, ids) for link in self.links.links if (ids := link.streams.due(k))]
        if not work:
            return []
        sn = LiveSnapshot(self)  # fields computed as the due encoders read them
        cache: dict[int, Encoded] = {}
        step_inputs, status = None, 0
        pending: list[Pending] = []
        heartbeat = False
        for link, ids in work:
            out: list[tuple[int, Values]] = []
            mask, others, beat = self._split(link.sends_raw_frames, ids)
            heartbeat |= beat
            for m in others:
                values = cache[m] if m in cache else cache.setdefault(m, ENCODERS[m](sn))
                if type(values) is tuple:
                    out.append((m, values))
                elif values is not None:  # several of one message (NAMED_VALUE_FLOAT)
                    out.extend((m, v) for v in values)
            if mask and (step_inputs is None or mask & STATUS_MASK & ~status):
                status |= mask & STATUS_MASK  # the status vector once, as far as it is read
                extra = (status_inputs(sn, status),) if status else ()
                step_inputs = state_inputs(self.sim, sn.time_boot_ms, sn.unix_usec,
                                           self._servo_outputs(), *extra)  # fmt: skip
            pending.append((link, mask, step_inputs, out))
        if heartbeat:
            self.last_heartbeat_wall = self.wall_now
        return pending

    def _send_telemetry(self, pending: list[Pending]) -> None:
        """Encoded telemetry (``_encode_telemetry``), in order on each link.

        Per link, the compiled frames of consecutive steps in one call; a step's other
        messages right after its compiled ones, in one batch.
        """
        framer = self._state_framer
        by_link: dict[Link, list[Pending]] = {}
        for p in pending:
            by_link.setdefault(p[0], []).append(p)
        for link, steps in by_link.items():
            run: list[tuple[int, tuple[Any, ...]]] = []
            for _, mask, step_inputs, out in steps:
                if mask and step_inputs is not None:  # a mask comes with its inputs
                    run.append((mask, step_inputs))
                if out:
                    if run:
                        link.send_state(framer, run, more=True)
                        run = []
                    link.send_values(out)
            if run:
                link.send_state(framer, run)

    def snapshot(self) -> Snapshot:
        """Telemetry view of the current step (every field computed now)."""
        return LiveSnapshot(self).filled()

    def message_now(self, msgid: int) -> Any:
        """One message as it would be streamed now (REQUEST_MESSAGE), a pymavlink object.

        None if there is none now; a tuple of them where the encoder gives several
        (NAMED_VALUE_FLOAT).
        """
        enc = ENCODERS.get(msgid)
        values = enc(LiveSnapshot(self)) if enc is not None else None
        if values is None:
            return None
        if isinstance(values, list):
            return tuple(message(msgid, v) for v in values)
        return message(msgid, values)

    def hold_telemetry(self, on: bool) -> None:
        """Send telemetry in full datagrams (``LinkSet.hold``): for ``--speedup max``."""
        self.links.hold(on)

    def flush_telemetry(self) -> None:
        """Send the telemetry held back (``hold_telemetry``)."""
        self.links.flush()

    def send_heartbeat(self) -> None:
        """HEARTBEAT on every link now (the loop's wall-clock floor)."""
        self.links.broadcast(self.message_now(mavlink.MAVLINK_MSG_ID_HEARTBEAT))
        self.last_heartbeat_wall = self.wall_now

    # ----------------------------------------------------------------- GCS failsafe
    def _gcs_heartbeat(self) -> None:
        self.gcs.heard(wall_now=self.wall_now, t=self.sim.t)

    def check_failsafes(self) -> None:
        """Run the GCS-failsafe check once (the loop calls this a few times per second)."""
        self.gcs.check(self.sim, wall_now=self.wall_now,
                       gcs_sysid=lambda: int(self.params.get("MAV_GCS_SYSID")))  # fmt: skip
        self._send_events()

    # ----------------------------------------------------------------- parameters, reboot
    def load_params(self) -> None:
        """Apply the parameter file over the defaults and count this boot (STAT_BOOTCNT)."""
        if not self.store.exists():
            return
        self.store.load_into(self.params)
        self._count_boot()

    def save_params(self) -> None:
        """Write the kept parameter values to the parameter file (if any)."""
        self.store.save(self.params)

    def _count_boot(self) -> None:
        boots = int(self.params.get("STAT_BOOTCNT"))
        self.params.set("STAT_BOOTCNT", min(boots + 1, 65535))
        self.save_params()

    def reboot(self) -> None:
        """MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, after its ACK: the vehicle restarts in place.

        The core restarts its computer (``Engine.reboot``); the parameters keep their values
        (and the file), the links stay and go back to their endpoint's stream rates, a
        mission transfer in progress ends, the GCS failsafe waits for a heartbeat again.
        """
        self.sim.reboot()
        self.links.reset_streams()
        self.missions.abort_transfer()
        self.gcs.forget()
        if self.store.exists():
            self._count_boot()
        boot = int(self.params.get("STAT_BOOTCNT"))
        self.sim.notify(f"remus-sitl {__version__}: rebooted (boot {boot})")  # one 50-char text
        self.sim.notify("Frame: REMUS 100 torpedo")
        self._send_events()

    def close(self) -> None:
        """Close the recording and the sockets (idempotent)."""
        try:
            self.sim.close()
        finally:
            self.links.close()
