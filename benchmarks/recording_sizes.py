"""Recording size per simulated hour at 100 Hz and at 10 Hz, flying a survey (issue 20).

Each run is the real ``remus-sitl`` (``--speedup max``, default telemetry to a ground client on
loopback) flying a lawnmower survey in AUTO for the given simulated time, recorded at each
rate; the figures are the file sizes divided by the simulated hours. ``--load`` then opens the
last file in a headless viewer (127.0.0.1 only), times the load and saves a screenshot.

    python benchmarks/recording_sizes.py                         # 1 h at 100 Hz and at 10 Hz
    python benchmarks/recording_sizes.py --hours 8 --rates 10 --load --keep runs/
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

from _harness import REPO  # noqa: F401  (puts this checkout first on sys.path)

from ground.spawn import spawn_sitl
from sitl.geo import GeoPoint, geo_of

HOME = GeoPoint(lat_deg=41.524, lon_deg=-70.671)
LEG_M, SPACING_M, DEPTH_M, SPEED_M_S = 1000.0, 20.0, 10.0, 1.5
PROGRESS_WALL_S = 15.0


def survey_file(path: Path, hours: float) -> Path:
    """A QGC WPL 110 lawnmower: legs of LEG_M north/south, SPACING_M apart, long enough."""
    from autopilot.guidance import Point

    legs = math.ceil(hours * 3600.0 * SPEED_M_S / (LEG_M + SPACING_M)) + 2
    lines = [
        "QGC WPL 110",
        f"0\t1\t0\t16\t0\t0\t0\t0\t{HOME.lat_deg:.8f}\t{HOME.lon_deg:.8f}\t0\t1",
    ]
    lines.append(f"1\t0\t2\t178\t0\t{SPEED_M_S}\t-1\t0\t0\t0\t0\t1")
    seq = 2
    for leg in range(legs):
        east = leg * SPACING_M
        for north in (0.0, LEG_M) if leg % 2 == 0 else (LEG_M, 0.0):
            g = geo_of(Point(north=north, east=east), origin=HOME)
            lines.append(f"{seq}\t0\t3\t16\t0\t5\t0\t0\t{g.lat_deg:.8f}\t{g.lon_deg:.8f}"
                         f"\t{-DEPTH_M}\t1")  # fmt: skip
            seq += 1
    path.write_text("\n".join(lines) + "\n")
    return path


def fly(record: Path, *, hours: float, rate_hz: float | None, mission: Path) -> float:
    """Fly the survey for ``hours`` simulated hours; returns the wall seconds."""
    args = ["--paused", "--duration", f"{hours * 3600.0:g}",
            "--home", f"{HOME.lat_deg},{HOME.lon_deg},0,0"]  # fmt: skip
    if rate_hz is not None:
        args += ["--record-hz", f"{rate_hz:g}"]
    sim = spawn_sitl(record=record, extra_args=args)
    v = sim.vehicle
    try:
        v.upload_mission(mission)
        v.arm()
        v.start_mission()
        t0 = time.monotonic()
        v.resume()
        while sim.process.poll() is None:
            time.sleep(0.5)
            if time.monotonic() - t0 > PROGRESS_WALL_S:
                t0 = time.monotonic()
                print(f"    t = {v.telemetry.time_boot_s / 3600.0:.2f} h simulated", flush=True)
        wall = time.monotonic() - t0
    finally:
        code = sim.stop()
    if code != 0:
        raise RuntimeError(f"SITL exited with {code}: {sim.log_tail()}")
    return wall


def main() -> None:
    """Fly, measure, print the sizes per simulated hour (and the viewer load with --load)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=1.0, help="simulated hours per run")
    ap.add_argument("--rates", default="100,10", help="recording rates (Hz), comma separated")
    ap.add_argument("--load", action="store_true", help="time the last file's viewer load")
    ap.add_argument("--keep", type=Path, help="keep the recordings in this directory")
    args = ap.parse_args()
    rates = [float(r) for r in args.rates.split(",")]
    with tempfile.TemporaryDirectory(prefix="remus-sizes-") as tmp:
        out = args.keep or Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        mission = survey_file(Path(tmp) / "survey.waypoints", args.hours)
        print(f"survey: {args.hours:g} h simulated per run, default telemetry, --speedup max")
        path = out
        for rate in rates:
            path = out / f"survey-{args.hours:g}h-{rate:g}hz.rrd"
            t0 = time.perf_counter()
            fly(path, hours=args.hours, rate_hz=None if rate >= 100 else rate, mission=mission)
            size = path.stat().st_size
            print(f"  {rate:5g} Hz: {size / 2**20:8.1f} MiB = {size / 2**20 / args.hours:6.1f} "
                  f"MiB per simulated hour ({time.perf_counter() - t0:.0f} s wall)")  # fmt: skip
        if args.load:
            from recording_viewer import open_headless

            shot = out / f"{path.stem}.png"
            known, drawn = open_headless(path, screenshot=shot, at_s=args.hours * 3600.0 * 0.75)
            print(f"  viewer: {path.name} known end to end after {known:.1f} s, every view "
                  f"drawn after {drawn:.1f} s (headless, CPU), {shot}")  # fmt: skip


if __name__ == "__main__":
    main()
