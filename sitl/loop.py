"""The run loop: the one module that sleeps.

Simulated time is ``k * dt``; the loop only decides *when in wall time* step k runs: at
``anchor + (k - k_anchor) * dt / speedup``, or immediately when the speed-up is infinite (then
in blocks of steps between the instants that could change them: ``MavlinkVehicle.step``). A host
that falls behind runs late rather than dropping steps (and re-anchors instead of bursting to
catch up). Independently of simulated time, a HEARTBEAT goes out at least once per wall second
so clients keep the link while the simulation is slow. The achieved real-time factor is measured
every wall second (``MavlinkVehicle.rtf``, streamed as NAMED_VALUE_FLOAT "RTF") and logged
every 10 s.

Pacing sleeps until the next step's deadline (computed from the anchor, so errors do not
accumulate). Before the first HEARTBEAT the compiled kernels are loaded (or compiled, on the
first run after an install: several seconds), so the first HEARTBEAT means "ready": no command
a client sends after it waits on a compile. Then the objects alive after start-up (~100k:
numba, rerun, pymavlink) are frozen out of the cyclic garbage collector (``gc.freeze``): a full
collection over them takes ~20 ms, which would otherwise stall one step now and then and show
up as telemetry jitter.
"""

from __future__ import annotations

import gc
import logging
import math
import select
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from sitl.mavlink.endpoints import local_queues
from sitl.mavlink.vehicle import MAX_BLOCK_STEPS, MavlinkVehicle

log = logging.getLogger(__name__)

HEARTBEAT_FLOOR_S = 1.0
RTF_WINDOW_S = 1.0
RTF_LOG_S = 10.0
FAILSAFE_CHECK_S = 0.1
#: Longest single sleep, so stop requests and the heartbeat floor stay responsive (s).
MAX_SLEEP_S = 0.1
#: Longest a paused vehicle waits for input before its heartbeat floor, GCS failsafe and
#: stop request are looked at again (s); input itself is answered as it arrives.
PAUSE_WAIT_S = 0.02
#: Kernel loading slower than this (s) was a compile (first run after an install): say so.
COMPILE_NOTE_S = 1.0
#: Behind schedule by more than this (s): re-anchor rather than run a catch-up burst.
MAX_LAG_S = 0.25
#: At --speedup max, telemetry leaves in full datagrams, and what is left at least this
#: often (wall s): a client sees it at most this late (``MavlinkVehicle.hold_telemetry``).
TELEMETRY_FLUSH_S = 0.005
#: At --speedup max, how often (wall s) the receive queues of the clients on this host are
#: looked at (``endpoints.local_queues``, about 40 us): the SITL sends telemetry faster than
#: a Python client reads it, and the kernel would drop what does not fit its buffer.
CLIENT_CHECK_S = 0.003
#: A local client whose queue holds more than this share of its receive buffer is waited
#: for, until it is down to ``CLIENT_RESUME``, at most ``CLIENT_WAIT_S`` at a time: a client
#: that stopped reading slows the SITL to a few times real time, it does not stop it.
CLIENT_BEHIND = 0.25
CLIENT_RESUME = 0.125
CLIENT_WAIT_S = 0.2
#: The wait's poll (wall s), the network answered between polls.
CLIENT_POLL_S = 0.0005


class StopFlag(Protocol):
    """Anything with ``is_set()`` (a threading.Event, or a flag set by a signal handler)."""

    def is_set(self) -> bool:
        """True once a stop was requested."""
        ...


@dataclass(frozen=True, slots=True)
class RunResult:
    """How a run ended."""

    steps: int
    wall_s: float


def run(sim: MavlinkVehicle, *, stop: StopFlag, duration_steps: int | None = None) -> RunResult:
    """Step ``sim`` until ``stop`` is set or ``duration_steps`` steps have run.

    Args:
        sim: The vehicle (its pacing may change while running: SIM_SPEEDUP, SIM_PAUSE).
        stop: Stop request, polled every step.
        duration_steps: Total simulated steps (from k = 0), or None for no limit.

    Returns:
        Steps run and the wall time taken.
    """
    clock = time.monotonic
    dt = sim.dt
    _warm_up(sim)  # before the first HEARTBEAT: once a client sees us, no command waits
    sim.wall_now = clock()
    sim.send_heartbeat()
    start = clock()
    start_k = sim.k
    pacing = sim.pacing
    anchor, anchor_k, speed = start, sim.k, pacing.speedup
    rtf_wall, rtf_k, log_wall, fs_wall, flush_wall = start, sim.k, start, start, start
    client_wall = start
    held = False
    while not stop.is_set() and (duration_steps is None or sim.k < duration_steps):
        if not pacing.runnable:  # paused (lock-step): time resumes from here, unhurried
            sim.hold_telemetry(held := False)
            _idle_paused(sim, stop)
            anchor = rtf_wall = clock()
            anchor_k = rtf_k = sim.k
            continue
        now = sim.wall_now = clock()
        if pacing.speedup != speed:
            anchor, anchor_k, speed = now, sim.k, pacing.speedup
        if math.isinf(speed):  # as fast as possible: blocks of steps
            if not held:
                sim.hold_telemetry(held := True)
            left = MAX_BLOCK_STEPS if duration_steps is None else duration_steps - sim.k
            sim.step(min(MAX_BLOCK_STEPS, left))
            if now - flush_wall >= TELEMETRY_FLUSH_S:
                sim.flush_telemetry()
                flush_wall = now
            if now - client_wall >= CLIENT_CHECK_S:
                client_wall = now
                _wait_for_clients(sim, stop, clock)
        else:
            if held:
                sim.hold_telemetry(held := False)
            sim.step()
        if now - sim.last_heartbeat_wall >= HEARTBEAT_FLOOR_S:
            sim.send_heartbeat()
        if now - rtf_wall >= RTF_WINDOW_S:
            sim.rtf = (sim.k - rtf_k) * dt / (now - rtf_wall)
            rtf_wall, rtf_k = now, sim.k
            if now - log_wall >= RTF_LOG_S:
                log_wall = now
                target = "max" if math.isinf(speed) else f"{speed:g}"
                log.info("t=%.1f s  real-time factor %.2f (speed-up %s)", sim.t, sim.rtf, target)
        if now - fs_wall >= FAILSAFE_CHECK_S:
            fs_wall = now
            sim.check_failsafes()
        if not math.isinf(speed):
            delay = anchor + (sim.k - anchor_k) * dt / speed - clock()
            if delay > 0.0:
                _sleep(sim, delay, stop)
            elif delay < -MAX_LAG_S:
                anchor, anchor_k = clock(), sim.k
    sim.hold_telemetry(False)
    return RunResult(sim.k - start_k, clock() - start)


def _wait_for_clients(sim: MavlinkVehicle, stop: StopFlag, clock: Callable[[], float]) -> None:
    """At --speedup max, wait for the clients on this host that are behind (Linux).

    A client whose receive queue holds more than ``CLIENT_BEHIND`` of its buffer is waited
    for, the network answered meanwhile, until every queue is down to ``CLIENT_RESUME`` or
    ``CLIENT_WAIT_S`` has passed: ``--speedup max`` runs as fast as its slowest local client
    reads, and the telemetry it sends arrives whole. What is simulated does not change, only
    when; remote clients cannot be asked, and are not.
    """
    peers = sim.links.loopback_peers()
    if not peers:
        return
    ports = frozenset(port for _, port in peers)
    ipv6 = any(":" in host for host, _ in peers)
    if not _behind(local_queues(ports, ipv6=ipv6), CLIENT_BEHIND):
        return
    sim.flush_telemetry()  # what is held goes too: the client reads it as it catches up
    end = clock() + CLIENT_WAIT_S
    while not stop.is_set() and clock() < end:
        time.sleep(CLIENT_POLL_S)
        sim.wall_now = clock()
        sim.service()
        sim.flush_telemetry()  # a reply to what came in leaves now
        if not _behind(local_queues(ports, ipv6=ipv6), CLIENT_RESUME):
            return


def _behind(queues: dict[int, tuple[int, int]], share: float) -> bool:
    """Whether any queue holds more than ``share`` of its buffer."""
    return any(queued > share * capacity for queued, capacity in queues.values())


def _warm_up(sim: MavlinkVehicle) -> None:
    """One-time costs before the first HEARTBEAT and the clock start.

    The vehicle loads (or compiles) its kernels (``MavlinkVehicle.warm_up``); then the objects
    alive after start-up are frozen out of the cyclic garbage collector (see the module
    docstring).
    """
    start = time.monotonic()
    sim.warm_up()
    took = time.monotonic() - start
    if took > COMPILE_NOTE_S:
        log.info("compiled kernels ready in %.1f s (compiled once, cached for later runs)", took)
    gc.freeze()  # no gc.collect() first: 0-7 objects of garbage here, for 20-100 ms of work


def _idle_paused(sim: MavlinkVehicle, stop: StopFlag) -> None:
    """Simulated time stopped: answer MAVLink, keep the heartbeat floor and GCS failsafe."""
    fs_wall = -math.inf
    while not sim.pacing.runnable and not stop.is_set():
        sim.wall_now = now = time.monotonic()
        sim.service()
        if now - sim.last_heartbeat_wall >= HEARTBEAT_FLOOR_S:
            sim.send_heartbeat()
        if now - fs_wall >= FAILSAFE_CHECK_S:
            fs_wall = now
            sim.check_failsafes()
        wait_for_input(sim.links.filenos(), PAUSE_WAIT_S)


def wait_for_input(fds: list[int], timeout_s: float) -> None:
    """Until a datagram (or a socket error) arrives on one of ``fds``, or ``timeout_s`` passed.

    A lock-step client's next SIM_STEP or TIMESYNC is answered as soon as it arrives: its
    round trips, several per chunk of simulated time, bound how fast lock-step runs.
    """
    if not fds:
        time.sleep(timeout_s)
        return
    select.select(fds, [], [], timeout_s)


def _sleep(sim: MavlinkVehicle, delay: float, stop: StopFlag) -> None:
    """Sleep in short slices, keeping the wall-clock heartbeat floor."""
    end = time.monotonic() + delay
    while True:
        left = end - time.monotonic()
        if left <= 0.0 or stop.is_set():
            return
        time.sleep(min(left, MAX_SLEEP_S))
        sim.wall_now = now = time.monotonic()
        if now - sim.last_heartbeat_wall >= HEARTBEAT_FLOOR_S:
            sim.send_heartbeat()
