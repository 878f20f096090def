"""Wall-time overhead of the rerun recording at the fastest speedup (issue 5: target <= 15 %).

Runs the real plant plus an autopilot stand-in (a PD law that builds new command/state objects
and a new packed controller state every step, like the real step function; the cheapest loop,
so the worst case) and then, if ``autopilot`` is importable, the real NDI autopilot, each as
fast as possible, alternately with ``NullRecorder``, ``Recorder`` at every step (100 Hz) and
``Recorder`` at ``--record-hz 10`` (close included), and prints the best of each and the ratios
(issue 20: decimating must make ``record`` cheaper, not dearer). Each step is handed over as
a decimated recording takes it: ``Recorder.record_packed`` with the step's own state and
packed controller-state arrays (at the full rate the SITL's engine writes its rows into the
recorder's block itself instead; ``sitl_budget.py`` times the two in the SITL).

    python benchmarks/recording_overhead.py
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import _harness  # noqa: F401 (puts this checkout first on sys.path)
from _timing import machine_figure

from autopilot.layout import pack_state
from sitl.plant import load_vehicle
from sitl.recording import NullRecorder, Recorder, RecorderConfig
from sitl.recording.columns import packed_row

DT_S = 0.01
TARGET_OVERHEAD = 0.15


@dataclass(frozen=True, slots=True, kw_only=True)
class Command:
    delta_s: float
    delta_r: float
    n: float


@dataclass(frozen=True, slots=True, kw_only=True)
class ApState:
    z_d: float
    theta_d: float
    psi_d: float
    r_d: float
    n_cmd: float


class StandIn:
    """PD depth/heading law with fresh command/state objects each step (a cheap autopilot)."""

    def __init__(self) -> None:
        name = SimpleNamespace
        self.setpoint = SimpleNamespace(
            pitch_mode=name(name="DEPTH"),
            yaw_mode=name(name="HEADING"),
            speed_mode=name(name="RPM"),
            depth=5.0,
            pitch=0.0,
            heading=math.radians(30.0),
            yaw_rate=0.0,
            rpm=1500.0,
            speed=0.0,
        )

    def __call__(self, s: Any) -> tuple[Command, Any]:
        """The command and the packed controller state (``autopilot.layout``)."""
        sp = self.setpoint
        theta_d = max(-0.3, min(0.3, -0.2 * (sp.depth - s[8])))
        r_d = max(-0.2, min(0.2, 0.5 * (sp.heading - s[11])))
        cmd = Command(
            delta_s=max(-0.2, min(0.2, 2.0 * (s[10] - theta_d) + 1.0 * s[4])),
            delta_r=max(-0.2, min(0.2, -1.0 * (r_d - s[5]))),
            n=1500.0,
        )
        refs = ApState(z_d=sp.depth, theta_d=theta_d, psi_d=sp.heading, r_d=r_d, n_cmd=1500.0)
        return cmd, packed_row(cmd, refs)


class RealAutopilot:
    """The NDI autopilot of autopilot/ (issue 3) in ALT_HOLD-like DEPTH + HEADING modes."""

    def __init__(self, model: Any) -> None:
        import autopilot as ap

        self.ap, self.model, self.gains = ap, model, ap.load_gains()
        self.setpoint = ap.Setpoint(
            pitch_mode=ap.PitchMode.DEPTH,
            yaw_mode=ap.YawMode.HEADING,
            speed_mode=ap.SpeedMode.RPM,
            depth=5.0,
            heading=math.radians(30.0),
            rpm=1500.0,
        )
        self.state: Any = None

    def __call__(self, s: Any) -> tuple[Any, Any]:
        if self.state is None:
            self.state = self.ap.initial_state(s)
        cmd, self.state = self.ap.step(
            self.state,
            measurement=s,
            setpoint=self.setpoint,
            gains=self.gains,
            model=self.model,
            dt=DT_S,
        )
        return cmd, pack_state(self.state)  # the vector ``step`` made (no copy)


def run(model: Any, recorder: Any, *, steps: int, controller: Any) -> float:
    """Closed-loop run from 1 m depth; returns wall seconds (including recorder.close)."""
    s = model.initial_state(depth_m=1.0, u_m_s=1.5)
    sp = controller.setpoint
    t0 = time.perf_counter()
    for k in range(steps):
        cmd, ctl = controller(s)
        s = model.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), DT_S)  # a new array every step
        recorder.record_packed(k * DT_S, s, ctl, None, sp, "ALT_HOLD", True)
    recorder.close()
    return time.perf_counter() - t0


def compare(model: Any, make: Any, *, steps: int, repeats: int, label: str) -> None:
    """Alternate NullRecorder / Recorder 100 Hz / 10 Hz runs; print the best of each, ratios."""
    run(model, NullRecorder(), steps=500, controller=make())  # JIT warm-up
    rates = {"100 Hz": None, " 10 Hz": 10.0}
    null_s: list[float] = []
    rec_s: dict[str, list[float]] = {k: [] for k in rates}
    size: dict[str, int] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeats):
            null_s.append(run(model, NullRecorder(), steps=steps, controller=make()))
            for name, hz in rates.items():
                path = Path(tmp) / f"bench{i}-{name.strip()}.rrd"
                config = RecorderConfig(record_hz=hz)
                rec = Recorder.open(path, metadata={"benchmark": label}, config=config)
                rec_s[name].append(run(model, rec, steps=steps, controller=make()))
                size[name] = path.stat().st_size
    t_null = min(null_s)
    sim_s = steps * DT_S
    print(f"{label}: {steps} steps ({sim_s:g} s sim at 100 Hz), best of {repeats}")
    print(
        f"  NullRecorder        {t_null:7.3f} s {t_null / steps * 1e6:7.2f} us/step "
        f"({sim_s / t_null:.0f}x real time)"
    )
    for name in rates:
        t_rec = min(rec_s[name])
        extra = t_rec / t_null - 1.0
        verdict = "OK" if extra <= TARGET_OVERHEAD else "OVER"
        print(
            f"  Recorder {name}     {t_rec:7.3f} s {t_rec / steps * 1e6:7.2f} us/step "
            f"(+{(t_rec - t_null) / steps * 1e6:.2f} us/step), file {size[name] / 2**20:.1f} MiB; "
            f"ratio {t_rec / t_null:.3f}: overhead {100 * extra:.1f} % "
            f"(target <= {100 * TARGET_OVERHEAD:.0f} %: {verdict})"
        )
    full, deci = min(rec_s["100 Hz"]) - t_null, min(rec_s[" 10 Hz"]) - t_null
    print(f"  10 Hz recording costs {deci / full:.2f} of the 100 Hz one per step")


def main() -> None:
    """Stand-in autopilot (worst case: cheapest loop) and, if present, the real autopilot."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim-seconds", type=float, default=300.0)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    model = load_vehicle()
    steps = round(args.sim_seconds / DT_S)
    print(f'machine: python -m timeit "sum(range(1000))": {machine_figure()}')
    compare(model, StandIn, steps=steps, repeats=args.repeats, label="plant + autopilot stand-in")
    try:
        RealAutopilot(model)
    except Exception as e:  # autopilot/ is optional here (written concurrently)
        print(f"real autopilot not measured: {e}")
        return
    compare(
        model,
        lambda: RealAutopilot(model),
        steps=steps,
        repeats=args.repeats,
        label="plant + real autopilot (autopilot.step)",
    )


if __name__ == "__main__":
    main()
