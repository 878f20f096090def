"""Print the NDI autopilot's step-response acceptance table (issue 3).

Closed loop in process (plant + autopilot, no sockets), physics and control at dt = 0.01 s,
at 5000 rpm (about 5 m/s) and 1500 rpm (about 1.5 m/s), with the nominal inversion model and
four deliberately wrong ones (hydrodynamics x0.8 / x1.2, mass x0.9 / x1.1). Wrong models
must settle within twice the nominal time.

    PYTHONPATH=. python benchmarks/autopilot_steps.py [--markdown]
"""

from __future__ import annotations

import argparse
import math
import time

from autopilot import load_gains
from autopilot.evaluation import Channel, StepCase, StepResult, acceptance_cases, run_step
from sitl.plant import VehicleModel, load_vehicle

DT_S = 0.01
SPEEDS_RPM = (5000.0, 1500.0)
WRONG = {"hydro x0.8": (0.8, 1.0), "hydro x1.2": (1.2, 1.0), "mass x0.9": (1.0, 0.9),
         "mass x1.1": (1.0, 1.1)}  # fmt: skip
_DEG = 180.0 / math.pi
UNITS = {Channel.DEPTH: ("m", 1.0), Channel.PITCH: ("deg", _DEG), Channel.HEADING: ("deg", _DEG),
         Channel.YAW_RATE: ("deg/s", _DEG)}  # fmt: skip


def _row(case: StepCase, name: str, r: StepResult, *, limit: float) -> list[str]:
    unit, k = UNITS[case.channel]
    hold_unit, hk = (
        ("m", 1.0)
        if case.channel in (Channel.HEADING, Channel.YAW_RATE)
        else ("deg", 180.0 / math.pi)
    )
    ok = (
        r.overshoot <= case.overshoot_max
        and r.settling_time <= limit
        and abs(r.steady_error) <= case.band
    )
    return [
        f"{case.rpm:.0f}", case.channel.value, name,
        f"{r.overshoot * k:.3f} / {case.overshoot_max * k:.2f} {unit}",
        f"{r.settling_time:.2f} / {limit:.0f} s (+-{case.band * k:.1f} {unit})",
        f"{r.steady_error * k:+.4f} {unit}",
        f"{math.degrees(r.peak_fin_cmd):.2f} deg",
        f"{r.hold_dev * hk:.3f} {hold_unit}",
        "pass" if ok else "FAIL",
    ]  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--markdown", action="store_true", help="print a markdown table")
    args = ap.parse_args()
    plant = load_vehicle()
    gains = load_gains().replace(fin_max=plant.params.fin_max)
    models = {"nominal": plant} | {
        n: VehicleModel(plant.params.scaled(hydro=h, mass=m)) for n, (h, m) in WRONG.items()
    }
    head = ["rpm", "step", "model", "overshoot / max", "settling / limit", "steady error",
            "peak fin cmd", "other channel dev", "result"]  # fmt: skip
    rows = []
    t0 = time.perf_counter()
    for rpm in SPEEDS_RPM:
        for case in acceptance_cases(rpm):
            s0 = plant.initial_state(depth_m=case.start_depth, u_m_s=plant.speed_for_rpm(rpm))
            for name, model in models.items():
                r = run_step(case, plant=plant, model=model, gains=gains, s0=s0, dt=DT_S)
                limit = case.settle_by * (1.0 if name == "nominal" else 2.0)
                rows.append(_row(case, name, r, limit=limit))
    wall = time.perf_counter() - t0
    if args.markdown:
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
        for row in rows:
            print("| " + " | ".join(row) + " |")
    else:
        widths = [max(len(x[i]) for x in [head, *rows]) for i in range(len(head))]
        for row in [head, *rows]:
            print("  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)))
    fails = sum(r[-1] == "FAIL" for r in rows)
    print(
        f"\n{len(rows)} cases, {fails} failed, {wall:.1f} s wall; fin limit "
        f"{math.degrees(gains.fin_max):.1f} deg; pitch steps start at 20 m (they climb)"
    )


if __name__ == "__main__":
    main()
