"""Print the dead-reckoning error an environment's sensors predict for a submerged leg.

    python -m sitl.ocean.predict coastal_survey --distance 1000 --speed 1.5 --heading 17

A command-line front end of ``sitl.ocean.prediction.predicted_error`` (module docstring there
for the equation); bad arguments or files give a one-line error, not a traceback.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence

from sitl.ocean.environment import load_environment
from sitl.ocean.fields import EnvironmentFileError
from sitl.ocean.prediction import predicted_error


def _parser() -> argparse.ArgumentParser:
    summary = (__doc__ or "").split("\n", 1)[0]
    p = argparse.ArgumentParser(prog="python -m sitl.ocean.predict", description=summary)
    p.add_argument("environment", help="environment file or shipped name (e.g. coastal_survey)")
    p.add_argument("--distance", type=float, default=1000.0, help="leg length (m), default 1000")
    p.add_argument("--speed", type=float, default=1.5, help="speed over ground (m/s), default 1.5")
    p.add_argument(
        "--heading", type=float, default=None,
        help="leg heading (deg); default: the compass deviation averaged over headings",
    )  # fmt: skip
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the process exit code."""
    args = _parser().parse_args(argv)
    try:
        env = load_environment(args.environment)
    except EnvironmentFileError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if env.sensors is None:
        print(f"error: {env.source or args.environment} has no [sensors]: navigation is perfect",
              file=sys.stderr)  # fmt: skip
        return 2
    heading = None if args.heading is None else math.radians(args.heading)
    try:
        pred = predicted_error(env.sensors, env.navigation, distance_m=args.distance,
                               speed_m_s=args.speed, heading_rad=heading)  # fmt: skip
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"{env.name}: {args.distance:g} m at {args.speed:g} m/s in bottom lock from a GPS fix")
    pct = 100.0 * pred.per_distance
    print(f"  2-D RMS error      {pred.drms_m:8.2f} m  ({pct:.2f} % of distance)")
    print(f"  along-track sd     {pred.along_sd_m:8.2f} m")
    print(f"  cross-track sd     {pred.cross_sd_m:8.2f} m")
    print(f"  cross-track mean   {pred.cross_mean_m:8.2f} m  (compass deviation at this heading)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
