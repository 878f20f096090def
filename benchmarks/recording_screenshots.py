"""The screenshots of docs/recordings.md: a survey in a current over a sloping seafloor.

Flies a short lawnmower in process (the AUTO mission executor, the NDI autopilot and the plant
with an ocean current; no MAVLink), records it with the mission and the environment drawn as
the SITL and the ocean model call them, then opens the file in a headless viewer (127.0.0.1)
and saves the whole layout, the vehicle close-up and the plots as small PNGs.

    python benchmarks/recording_screenshots.py --out docs/images
"""

from __future__ import annotations

import argparse
import math
import tempfile
from pathlib import Path

import numpy as np
from _harness import REPO  # noqa: F401  (puts this checkout first on sys.path)
from PIL import Image
from recording_viewer import HeadlessViewer

import autopilot as ap
import autopilot.mission_executor as mx
from autopilot.guidance import Point
from autopilot.types import PitchMode, Setpoint, SpeedMode, YawMode
from sitl.plant import load_vehicle
from sitl.recording import Recorder, RecorderConfig, mission_path

DT_S = 0.01
EXECUTOR_EVERY = 10  # steps, as the SITL runs it (10 Hz)
CURRENT_NED_M_S = np.array([0.03, 0.03, 0.0])  # m/s: weak (stronger ones upset the NDI yaw loop)
SHOT_AT_S = 150.0  # in the turn onto the second leg
PALETTE_COLOURS = 192  # small PNGs: an adaptive palette is plenty for flat UI colours


def survey() -> list[mx.MissionItem]:
    """Home, a speed, then a lawnmower of 120 m legs 25 m apart, at 8 and 12 m depth."""
    items: list[mx.MissionItem] = [mx.Home(position=Point(north=0.0, east=0.0))]
    items.append(mx.ChangeSpeed(speed_m_s=1.5))
    for leg in range(4):
        east = 25.0 * leg
        for north in (10.0, 130.0) if leg % 2 == 0 else (130.0, 10.0):
            depth = 8.0 if leg < 2 else 12.0
            items.append(mx.Waypoint(position=Point(north=north, east=east), depth=depth))
    return [*items, mx.Surface()]


def seafloor() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A seafloor sloping from 18 m in the west to 30 m in the east, with a ripple."""
    north, east = np.arange(-20.0, 161.0, 10.0), np.arange(-20.0, 121.0, 10.0)
    nn, ee = np.meshgrid(north, east, indexing="ij")
    return north, east, 18.0 + 0.09 * (ee + 20.0) + 0.8 * np.sin(nn / 15.0)


def fly(path: Path, *, duration_s: float) -> None:
    """The survey, recorded at every step with the mission, seafloor and current drawn."""
    model = load_vehicle()
    gains = ap.load_gains().replace(fin_max=model.params.fin_max)  # as the SITL does
    items = survey()
    p = model.params
    config = RecorderConfig(hull_length_m=p.length, hull_diameter_m=p.diameter)
    rec = Recorder.open(path, metadata={"screenshots": "survey in a current"}, config=config)
    route = mission_path(items)
    rec.mission(0.0, route.points_ned, route.labels)
    rec.environment(seafloor=seafloor(), current=CURRENT_NED_M_S)
    s = model.initial_state(u_m_s=1.5)
    s[11] = 0.0
    st = ap.initial_state(s)
    params = mx.ExecutorParams(cruise_speed_m_s=1.5)
    ex = mx.start(items, nav=mx.nav_from_state(s), params=params)
    sp = Setpoint()
    for k in range(round(duration_s / DT_S)):
        if k % EXECUTOR_EVERY == 0:
            out = mx.step(ex, items=items, nav=mx.nav_from_state(s), t_s=k * DT_S, params=params)
            ex, ref = out.state, out.reference
            sp = Setpoint(pitch_mode=PitchMode.DEPTH, yaw_mode=YawMode.HEADING,
                          speed_mode=SpeedMode.SPEED, depth=ref.depth, heading=ref.heading,
                          speed=max(ref.speed, 0.1))  # fmt: skip
        cmd, st = ap.step(st, measurement=s, setpoint=sp, gains=gains, model=model, dt=DT_S)
        s = model.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), DT_S, current_ned=CURRENT_NED_M_S)
        rec.record((k + 1) * DT_S, state=s, command=cmd, setpoint=sp, ap_state=st, mode="AUTO")
    rec.close()


def small_png(src: Path, dst: Path, *, box: tuple[float, ...] | None = None) -> None:
    """Crop (fractions of the width/height) and save with an adaptive palette."""
    img = Image.open(src).convert("RGB")
    if box is not None:
        w, h = img.size
        img = img.crop((round(box[0] * w), round(box[1] * h), round(box[2] * w), round(box[3] * h)))
    img.quantize(colors=PALETTE_COLOURS, method=Image.Quantize.MEDIANCUT).save(dst, optimize=True)
    print(f"  {dst} {img.size[0]}x{img.size[1]}, {dst.stat().st_size / 1024:.0f} KiB")


def main() -> None:
    """Record the survey and save the three screenshots."""
    ap_ = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap_.add_argument("--out", type=Path, default=Path("docs/images"))
    ap_.add_argument("--at", type=float, default=SHOT_AT_S, help="sim time of the pictures (s)")
    args = ap_.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="remus-shots-") as tmp:
        rrd = Path(tmp) / "survey.rrd"
        fly(rrd, duration_s=math.ceil(args.at + 30.0))
        viewer = HeadlessViewer(size="1600x900")
        try:
            known = viewer.open(rrd)
            print(f"loaded in {known:.1f} s, drawn {viewer.drawn(at_s=args.at):.1f} s later")
            full = Path(tmp) / "full.png"
            viewer.screenshot(full, at_s=args.at)
            close = Path(tmp) / "vehicle.png"
            viewer.screenshot(close, at_s=args.at, view="Vehicle (NED, camera follows)")
        finally:
            viewer.close()
        small_png(full, args.out / "recording-layout.png")
        small_png(close, args.out / "recording-vehicle.png")
        small_png(full, args.out / "recording-plots.png", box=(5 / 11, 0.04, 1.0, 0.78))


if __name__ == "__main__":
    main()
