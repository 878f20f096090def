"""Open-loop demo of the plant: speed versus rpm and the fixed-fin instability (no MAVLink).

remus-demo            # or: python -m sitl.demo
"""

from __future__ import annotations

import argparse
import math

from autopilot.state import I_THETA, I_U, I_Z
from sitl.plant import PlantFault, VehicleFileError, load_vehicle

DT_S = 0.01


def main(argv: list[str] | None = None) -> int:
    """Print a short table of open-loop runs; returns the exit code."""
    parser = argparse.ArgumentParser(prog="remus-demo", description=__doc__)
    parser.add_argument("--vehicle", help="vehicle TOML file (default: REMUS 100)")
    args = parser.parse_args(argv)
    try:
        model = load_vehicle(args.vehicle)
    except VehicleFileError as exc:
        parser.exit(2, f"remus-demo: {exc}\n")
    print(f"{model.params.name}: open loop, fins fixed at 0, from 5 m depth at rest")
    heads = ("rpm", "steady u (m/s)", "u@10s", "u@30s", "depth@30s", "pitch@30s")
    widths = (6, 15, 7, 7, 10, 10)
    print(" ".join(f"{h:>{w}}" for h, w in zip(heads, widths, strict=True)))
    for rpm in (1000.0, 1500.0, 3000.0, 5000.0):
        s = model.initial_state(depth_m=5.0)
        speeds = {1000: math.nan, 3000: math.nan}
        note = ""
        try:
            for i in range(1, round(30.0 / DT_S) + 1):
                s = model.step(s, (0.0, 0.0, rpm), DT_S)
                if i in speeds:
                    speeds[i] = s[I_U]
        except PlantFault:
            note = f"  pitch guard (80 deg) hit at t={i * DT_S:.1f} s"
        print(
            f"{rpm:6.0f} {model.speed_for_rpm(rpm):15.3f} {speeds[1000]:7.3f} {speeds[3000]:7.3f}"
            f" {s[I_Z]:10.2f} {math.degrees(s[I_THETA]):10.1f}{note}"
        )
    print("The fixed-fin vehicle pitches away from level: Prestero's REMUS is open-loop unstable")
    print("(Munk moment), so depth and heading need the autopilot.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
