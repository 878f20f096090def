"""The SITL's per-step budget at --speedup max, part by part, in one process (issue 17 item 2).

    python benchmarks/sitl_budget.py [--steps 30000] [--rounds 3]

Issue 17 asks the SITL, flying with the default streams to a client and recording on at
``--speedup max``, for at least 60 % of the bare core loop's real-time factor: at most
1 / 0.6 = 1.67 bare core steps per step in all. This script takes the process apart, with
the vehicle built as ``remus-sitl`` builds it (``sitl.app.build``) and flown as
``sitl_process.py`` flies it (armed GUIDED, 5 m, heading 90 deg, 1500 rpm), stepping it as
the run loop does at ``--speedup max`` (blocks, telemetry held for full datagrams), its
telemetry sent to a loopback socket nobody reads (the kernel drops it), rerun imported
before timing. Rows, interleaved round by round, best of N, wall microseconds per step:

* the bare core loop, ``Simulation.step`` (what ``sitl_process.py`` compares against);
* the MAVLink vehicle with every message free (the Python encoders and the compiled
  framer replaced by ones that send nothing), its blocks as run: blocks, socket polls,
  stream scheduling, events (the vehicle's own cost);
* the MAVLink vehicle with every message from the Python encoders, no recording (the
  telemetry as it was before the compiled framer, ``sitl.mavlink.state_frames``);
* the MAVLink vehicle as it runs: every default-stream message framed compiled, in still
  water from the steps a block kept (``Simulation.step_kept``: one compiled call per link for
  all the block's telemetry), in an ocean a block's in one call per link and a few from the
  Python encoders, no recording (adds the telemetry);
* the same with recording on (adds the recorder's per-step row and rerun's threads);
* the same with each step handed to the recorder in a call of its own
  (``Recorder.record_packed``, as a decimated recording does, and as the engine did before
  ``sitl.recording.rows``: it copies the step into the block), against the engine writing
  its rows itself;
* a ceiling: recording on, only the compiled messages sent, the others free (what any
  further work on the Python encoders could reach at best), and the same without recording;
* the recording in a process of its own (``--record-process``), as run and with the same
  ceiling: the best the present design reaches, with rerun's work off the loop's core and
  every Python-encoded message free;
* the core's own steps timed where the vehicle calls them (``step_kept``, and
  ``step_until_event`` where no block can keep its steps; no recording): the same work as
  the bare loop, slower there by the calls' own cost and because the Python around them
  evicts the core's code and data from the CPU's caches.

Then the budget 60 % leaves besides the core, the messages sent per simulated second, and the
least one message costs in CPython: one precompiled ``struct`` payload from six state
entries, the header and the CRC (``fastcrc``), no message object.
"""

from __future__ import annotations

import argparse
import math
import socket
import struct
import sys
import tempfile
import time
import timeit
from collections.abc import Callable
from pathlib import Path
from typing import Any

import _harness  # noqa: F401 (puts this checkout first on sys.path)
from _timing import machine_figure

from sitl.app import build
from sitl.cli import build_parser
from sitl.core import Simulation, simulation
from sitl.mavlink import vehicle as vehicle_module
from sitl.mavlink.link import Link
from sitl.mavlink.vehicle import MAX_BLOCK_STEPS, MavlinkVehicle
from sitl.recording import stream  # noqa: F401 (rerun imported before timing)

TARGET_CORE_RATIO = 0.60
BLOCK = MAX_BLOCK_STEPS  # the run loop's


def _fly(sim: Simulation) -> None:
    sim.warm_up()
    sim.step(10)
    sim.arm()
    sim.set_mode("GUIDED")
    sim.set_rpm(1500)
    sim.set_depth(5.0)
    sim.set_heading(math.radians(90))


def _vehicle(record_dir: str | None, port: int, *, process: bool = False) -> MavlinkVehicle:
    args = ["--no-params", "--speedup", "max", "--out", f"udpout:127.0.0.1:{port}"]
    args += ["--record", f"{record_dir}/budget.rrd"] if record_dir else ["--no-record"]
    args += ["--record-process"] if process else []
    v = build(build_parser().parse_args(args)).vehicle
    _fly(v.sim)
    v.hold_telemetry(True)
    return v


def _core_in_place(v: MavlinkVehicle, steps: int) -> float:
    """Wall us per step of the core's own steps (``step_until_event``) in the vehicle's run.

    The same steps as the bare loop, timed where the vehicle calls them, between its
    telemetry (no recording): what the Python around the core costs the core itself.
    """
    sim, took, ran = v.sim, [0.0], [0]

    def timed(real: Callable[..., Any]) -> Callable[..., Any]:
        def run(*args: Any, **kw: Any) -> Any:
            k0, t0 = sim.k, time.perf_counter()
            out = real(*args, **kw)
            took[0] += time.perf_counter() - t0
            ran[0] += sim.k - k0
            return out

        return run

    sim.step_until_event = timed(sim.step_until_event)  # type: ignore[method-assign]
    sim.step_kept = timed(sim.step_kept)  # type: ignore[method-assign]
    try:
        _run_vehicle(v, steps, silent=False)
    finally:
        del sim.step_until_event, sim.step_kept
    return took[0] / max(ran[0], 1) * 1e6


class _OneByOne:
    """A recorder the engine can only hand its steps one by one (no ``step_rows``)."""

    def __init__(self, recorder: Any) -> None:
        for name in (
            "record_packed",
            "event",
            "mission",
            "fence",
            "environment",
            "navigation",
            "close",
        ):
            setattr(self, name, getattr(recorder, name))


def _run_vehicle(
    v: MavlinkVehicle, steps: int, *, silent: bool, compiled: bool = True,
    python: bool = True,
) -> tuple[float, int]:  # fmt: skip
    """(wall us per step, messages sent) of ``steps`` steps in blocks, as the loop runs them.

    ``compiled`` False sends the state-derived messages from the Python encoders too;
    ``python`` False sends only the compiled ones (the others cost nothing: a ceiling).
    """
    encoders = vehicle_module.ENCODERS
    real = dict(encoders)
    sent = 0

    def counting(fn: Callable[[Any], Any]) -> Callable[[Any], Any]:
        def enc(sn: Any) -> Any:
            nonlocal sent
            msg = fn(sn)
            sent += len(msg) if isinstance(msg, list) else msg is not None
            return msg

        return enc

    for m, fn in real.items():
        encoders[m] = (lambda sn: None) if silent or not python else counting(fn)
    framer, raw = v._state_framer, Link.sends_raw_frames
    real_frames, real_kept = framer.frames_of, framer.kept

    def counted(fn: Callable[..., list[bytes]]) -> Callable[..., list[bytes]]:
        def frames(*args: Any, **kw: Any) -> list[bytes]:
            nonlocal sent
            data = fn(*args, **kw)
            sent += framer.count
            return data

        return frames

    def nothing(*args: Any, **kw: Any) -> list[bytes]:
        framer.count = 0
        return []

    if not compiled:  # the compiled messages off: every link as a signed one
        Link.sends_raw_frames = property(lambda link: False)  # type: ignore[method-assign]
    elif silent:  # the blocks as run, every message free
        framer.frames_of = framer.kept = nothing  # type: ignore[method-assign]
    else:
        framer.frames_of = counted(real_frames)  # type: ignore[method-assign]
        framer.kept = counted(real_kept)  # type: ignore[method-assign]
    try:
        k0 = v.sim.k
        t0 = time.perf_counter()
        while v.sim.k - k0 < steps:
            v.wall_now = time.monotonic()
            v.step(BLOCK)
        took = time.perf_counter() - t0
        v.flush_telemetry()
    finally:
        encoders.update(real)
        Link.sends_raw_frames = raw  # type: ignore[method-assign]
        framer.frames_of, framer.kept = real_frames, real_kept  # type: ignore[method-assign]
    return took / (v.sim.k - k0) * 1e6, sent


def _floor_us() -> float:
    """The least one message costs in CPython: ATTITUDE's payload, header and CRC."""
    import fastcrc
    import numpy as np

    crc = fastcrc.crc16.mcrf4xx
    payload_s, head_s, crc_s = struct.Struct("<Iffffff"), struct.Struct("<BBBBBBBHB"), \
        struct.Struct("<H")  # fmt: skip
    s = np.random.default_rng(0).random(15)

    def one() -> bytes:
        payload = payload_s.pack(1234, s[3], s[4], s[5], s[9], s[10], s[11])
        framed = head_s.pack(0xFD, len(payload), 0, 0, 7, 1, 1, 30, 0) + payload
        return framed + crc_s.pack(crc(framed[1:] + b"\x27", 0xFFFF))

    n = 100_000
    return min(timeit.repeat(one, number=n, repeat=5)) / n * 1e6


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=30_000, help="steps per row and round")
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    port = rx.getsockname()[1]
    bare = simulation()
    _fly(bare)
    with tempfile.TemporaryDirectory() as d:
        plain, recorded = _vehicle(None, port), _vehicle(d, port)
        Path(d, "single").mkdir()
        single = _vehicle(f"{d}/single", port)
        single.sim.recorder = _OneByOne(single.sim.recorder)  # type: ignore[assignment]
        Path(d, "process").mkdir()
        child = _vehicle(f"{d}/process", port, process=True)
        names = ("bare", "vehicle", "python", "telemetry", "recording", "single", "ceiling",
                 "bound", "in_place", "process", "best")  # fmt: skip
        best = dict.fromkeys(names, math.inf)
        per_sim_s = 0.0
        for _ in range(a.rounds):
            t0 = time.perf_counter()
            bare.step(a.steps)
            best["bare"] = min(best["bare"], (time.perf_counter() - t0) / a.steps * 1e6)
            best["vehicle"] = min(best["vehicle"], _run_vehicle(plain, a.steps, silent=True)[0])
            python = _run_vehicle(plain, a.steps, silent=False, compiled=False)[0]
            best["python"] = min(best["python"], python)
            us, sent = _run_vehicle(plain, a.steps, silent=False)
            best["telemetry"] = min(best["telemetry"], us)
            per_sim_s = sent / (a.steps * plain.sim.dt)
            best["recording"] = min(best["recording"],
                                    _run_vehicle(recorded, a.steps, silent=False)[0])  # fmt: skip
            best["single"] = min(best["single"], _run_vehicle(single, a.steps, silent=False)[0])
            best["ceiling"] = min(best["ceiling"], _run_vehicle(recorded, a.steps, silent=False,
                                                                python=False)[0])  # fmt: skip
            best["bound"] = min(best["bound"], _run_vehicle(plain, a.steps, silent=False,
                                                            python=False)[0])  # fmt: skip
            best["in_place"] = min(best["in_place"], _core_in_place(plain, a.steps))
            best["process"] = min(best["process"], _run_vehicle(child, a.steps, silent=False)[0])
            best["best"] = min(best["best"], _run_vehicle(child, a.steps, silent=False,
                                                          python=False)[0])  # fmt: skip
        for v in (plain, recorded, single, child):
            v.close()
    rx.close()
    b = best["bare"]
    rows = [
        ("bare core loop (Simulation.step)", b, ""),
        ("+ MAVLink vehicle, every message free", best["vehicle"], best["vehicle"] - b),
        (
            "+ telemetry, every message from Python",
            best["python"],
            best["python"] - best["vehicle"],
        ),
        (
            "+ telemetry (default streams, as run)",
            best["telemetry"],
            best["telemetry"] - best["vehicle"],
        ),
        ("+ recording", best["recording"], best["recording"] - best["telemetry"]),
    ]
    print(f"the SITL at --speedup max, one process, best of {a.rounds} x {a.steps} steps")
    print(f"{'row':<42} {'us/step':>8} {'the part':>9} {'x core':>7}")
    for name, us, part in rows:
        extra = f"{part:9.1f}" if part != "" else f"{'':9}"
        print(f"{name:<42} {us:8.1f} {extra} {us / b:7.2f}")
    budget = b / TARGET_CORE_RATIO - b
    floor = _floor_us()
    print(f"ratio to the core: {b / best['recording']:.0%} (target >= {TARGET_CORE_RATIO:.0%})")
    print(f"recording with each step handed over (record_packed): {best['single']:.1f} us/step, "
          f"{best['single'] - best['recording']:+.1f} against the engine writing its rows itself"
          )  # fmt: skip
    print(f"ceiling of the telemetry's encoders: {b / best['ceiling']:.0%} with recording "
          f"({best['ceiling']:.1f} us/step) if every message not framed compiled cost "
          "nothing")  # fmt: skip
    print(f"the same without recording: {b / best['bound']:.0%} ({best['bound']:.1f} us/step); "
          f"no message at all, no recording: {b / best['vehicle']:.0%}")  # fmt: skip
    print(f"recording in a process of its own (--record-process): {b / best['process']:.0%} "
          f"({best['process']:.1f} us/step); that and every message not framed compiled free, "
          f"the best the present design reaches: {b / best['best']:.0%} "
          f"({best['best']:.1f} us/step)")  # fmt: skip
    print(f"the core's own steps inside the SITL (telemetry, no recording): "
          f"{best['in_place']:.1f} us/step, {best['in_place'] / b:.2f} x the bare loop's: the "
          "Python around the core slows the core itself")  # fmt: skip
    print(f"budget besides the core at {TARGET_CORE_RATIO:.0%}: {budget:.1f} us/step; "
          f"spent: {best['recording'] - b:.1f} us/step")  # fmt: skip
    per_step = per_sim_s * plain.sim.dt
    each = (best["telemetry"] - best["vehicle"]) / per_step
    print(f"messages per simulated s: {per_sim_s:.1f} ({per_step:.2f} a step); telemetry "
          f"costs {each:.1f} us a message; CPython's floor for one: {floor:.2f} us")  # fmt: skip
    print(f'machine: python -m timeit "sum(range(1000))": {machine_figure()}')
    return 0


if __name__ == "__main__":
    sys.exit(main())
