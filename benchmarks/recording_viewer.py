"""Open a recording in a headless rerun viewer (127.0.0.1 only): time the load, save screenshots.

Needs a Vulkan adapter; on a machine without a GPU, Mesa's software one (Debian:
``apt-get install mesa-vulkan-drivers``). The viewer is started bound to loopback (the SDK's
``ViewerClient.spawn`` binds every interface) and stopped by its own process group.

    python benchmarks/recording_viewer.py RUN.rrd --at 120 --screenshot out.png
"""

from __future__ import annotations

import argparse
import io
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image
from rerun.experimental import ViewerClient

RERUN = Path(sys.executable).parent / "rerun"
START_WALL_S = 60.0  # a software-rendered viewer takes a few seconds to come up
LOAD_WALL_S = 600.0  # an eight-hour file on one CPU core
SETTLE_S = 3.0  # after the load, frames to lay out the views before a screenshot
SETTLED_PIXELS = 5e-4  # fraction of pixels that may still change in a drawn picture
PIXEL_LEVELS = 30  # grey levels (0-255) a pixel must change by to count


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class HeadlessViewer:
    """A headless ``rerun`` on 127.0.0.1 and a ViewerClient connected to it."""

    def __init__(self, *, size: str = "1600x900") -> None:
        self.port = _free_port()
        self.log = open(os.devnull, "wb")  # noqa: SIM115  (closed in close)
        self.proc = subprocess.Popen(
            [str(RERUN), "--headless", "--bind", "127.0.0.1", "--port", str(self.port),
             "--window-size", size], stdout=self.log, stderr=subprocess.STDOUT,
            start_new_session=True, env=dict(os.environ, RERUN_APP_ONLY="true"),
        )  # fmt: skip
        self.client = self._connect()

    def _connect(self) -> Any:
        end = time.monotonic() + START_WALL_S
        while True:
            try:
                client = ViewerClient.connect(f"rerun+http://127.0.0.1:{self.port}/proxy")
                client.get_state()
                return client
            except Exception:
                if time.monotonic() > end or self.proc.poll() is not None:
                    raise RuntimeError("the headless viewer did not start (Vulkan?)") from None
                time.sleep(0.5)

    def open(self, path: Path) -> float:
        """Open a recording; returns the wall seconds until the viewer knows all of it.

        The viewer's ``loading`` list empties before the data has arrived, so this waits for
        its ``sim_time`` timeline to reach the file's last simulated time. A file with a
        footer is then known end to end, but its chunks still stream in: see ``drawn``.
        """
        end_ns = last_sim_time_ns(path)
        t0 = time.monotonic()
        self.client.open(str(path))
        while time.monotonic() - t0 < LOAD_WALL_S:
            state = self.client.get_state()
            ends = [tl.end for r in state.recordings for tl in r.timelines if tl.name == "sim_time"]
            if not state.loading and ends and ends[0] is not None and ends[0] >= end_ns:
                return time.monotonic() - t0
            time.sleep(0.2)
        raise RuntimeError(f"{path} not loaded within {LOAD_WALL_S:g} s")

    def drawn(self, *, at_s: float) -> float:
        """With the cursor at ``at_s``: wall seconds until two pictures ``SETTLE_S`` apart match.

        That is when every view has all the data it shows (the plots span the whole run).
        "Match": under ``SETTLED_PIXELS`` of the pixels differ (the time bar's loading marks
        and a few points of a long trail keep changing).
        """
        self.pause()
        self.client.set_time("sim_time", duration=at_s)
        t0, last = time.monotonic(), None
        while time.monotonic() - t0 < LOAD_WALL_S:
            time.sleep(SETTLE_S)
            png = self.client.take_screenshot(max_size=800)
            img = np.asarray(Image.open(io.BytesIO(png)).convert("L"), dtype=np.int16)
            if last is not None and last.shape == img.shape:
                changed = float((np.abs(img - last) > PIXEL_LEVELS).mean())
                if changed < SETTLED_PIXELS:
                    return time.monotonic() - t0 - SETTLE_S
            last = img
        raise RuntimeError(f"the views did not settle within {LOAD_WALL_S:g} s")

    def _cursor(self) -> int | None:
        recordings = self.client.get_state().recordings
        return recordings[0].current_time if recordings else None

    def pause(self) -> None:
        """Stop the time cursor (a file opens playing); the play state is not in the state."""
        for _ in range(3):
            before = self._cursor()
            time.sleep(1.0)
            if self._cursor() == before:
                return
            self.client.run_command("recording.toggle_play_pause")
        raise RuntimeError("the viewer's time cursor does not stop")

    def screenshot(self, out: Path, *, at_s: float, view: str | None = None) -> None:
        """Cursor to sim time ``at_s``, let it draw, save the window (or one view by name)."""
        self.client.set_time("sim_time", duration=at_s)
        time.sleep(SETTLE_S)
        view_id = None
        if view is not None:
            views = {v.name: v.view_id for v in self.client.get_state().views}
            view_id = views[view]
        self.client.save_screenshot(str(out), view_id=view_id)

    def close(self) -> None:
        """Stop the viewer (its process group) and reap it."""
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        self.log.close()


def last_sim_time_ns(path: Path) -> int:
    """The last ``sim_time`` (ns) of a recording's plot series."""
    import pyarrow as pa
    from rerun.chunk import RrdReader

    last = 0
    for ch in RrdReader(path).stream().filter(content="/control/roll_deg", is_static=False):
        t = ch.to_record_batch().column("sim_time").cast(pa.int64()).to_numpy()
        last = max(last, int(t.max()))
    return last


def open_headless(path: Path, *, screenshot: Path, at_s: float) -> tuple[float, float]:
    """Load ``path`` in a fresh headless viewer and save a screenshot once it is drawn.

    Returns:
        Wall seconds until the viewer knew the whole file, and until every view was drawn.
    """
    viewer = HeadlessViewer()
    try:
        known = viewer.open(path)
        drawn = viewer.drawn(at_s=at_s)
        viewer.screenshot(screenshot, at_s=at_s)
        return known, known + drawn
    finally:
        viewer.close()


def main() -> None:
    """Time the load of a recording and save a screenshot."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("recording", type=Path)
    ap.add_argument("--at", type=float, default=0.0, help="sim time of the screenshot (s)")
    ap.add_argument("--screenshot", type=Path, default=Path("screenshot.png"))
    args = ap.parse_args()
    known, drawn = open_headless(args.recording, screenshot=args.screenshot, at_s=args.at)
    print(f"{args.recording}: known end to end after {known:.1f} s, every view drawn after "
          f"{drawn:.1f} s (headless, wall); screenshot {args.screenshot}")  # fmt: skip


if __name__ == "__main__":
    main()
