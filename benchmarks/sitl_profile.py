"""Where the SITL's time goes, flying with default streams and recording at --speedup max.

    python benchmarks/sitl_profile.py [--sim-s 120] [--rate 200] [--keep profile.txt]

Runs ``remus-sitl`` under py-spy (``pip install py-spy``; not a dependency of the project)
with a loopback client draining the telemetry, as ``sitl_process.py`` does, and prints each
part's share of the samples taken in the run loop (start-up, compile and closing left out).
A sample counts for the first part, in the order below, that any frame of its stack belongs
to: recording (the recorder and rerun's Python side; rerun's own threads are not sampled),
the socket, the snapshot, MAVLink framing, encoding, stream scheduling, inbound messages,
the core (plant, autopilot, vehicle logic), then the MAVLink vehicle's and the loop's own
code. ``--keep`` writes the collapsed stacks (py-spy's raw format) for a flame graph.
"""

from __future__ import annotations

import argparse
import collections
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from _harness import REPO, Client, fly_script, temp_dir
from _timing import machine_figure

PARTS = (
    ("recording", r"sitl/recording/|rerun/"),
    ("socket (sendto, poll)", r"endpoints\.py"),
    ("snapshot", r"live_snapshot\.py|snapshot \("),
    ("compiled framing, its inputs", r"state_telemetry\.py|state_frames\.py|status_values\.py"),
    ("framing (pack)", r"framing\.py|\.pack \(|_pack \("),
    ("encoding", r"encoders\.py|targets\.py|pilot_telemetry\.py|sitl/mavlink/imu\.py|power\.py"),
    ("stream scheduling", r"streams\.py"),
    ("inbound (parse, dispatch)", r"link\.py.*(poll|parse)|dispatch\.py|decode\.py|commands\.py"),
    ("core", r"sitl/core/|sitl/vehicle/|autopilot/|sitl/plant/|sitl/ocean/"),
    ("MAVLink vehicle, links", r"sitl/mavlink/"),
    ("loop", r"sitl/loop\.py"),
)


def shares(collapsed: str) -> tuple[collections.Counter[str], int]:
    """Samples per part in the run loop, and the loop's total, from py-spy's raw output."""
    rules = [(name, re.compile(rx)) for name, rx in PARTS]
    parts: collections.Counter[str] = collections.Counter()
    for line in collapsed.splitlines():
        stack, _, count = line.rpartition(" ")
        frames = stack.split(";")
        loop = [i for i, f in enumerate(frames) if f.startswith("run (sitl/loop.py")]
        if not loop or any("_warm_up" in f for f in frames):
            continue
        below = frames[loop[-1] + 1 :]
        name = next((n for n, rx in rules if any(rx.search(f) for f in below)), "loop")
        parts[name] += int(count)
    return parts, sum(parts.values())


def profile(*, sim_s: float, rate: int, py_spy: str) -> str:
    """py-spy's collapsed stacks of one flying, recording run at --speedup max."""
    with temp_dir() as d, tempfile.NamedTemporaryFile("r", suffix=".txt") as out:
        client = Client()
        args = ["--no-params", "--out", client.url, "--speedup", "max", "--duration",
                str(sim_s), "--script", fly_script(d), "--record", f"{d}/p.rrd"]  # fmt: skip
        cmd = [py_spy, "record", "-r", str(rate), "-o", out.name, "--format", "raw", "--",
               sys.executable, "-m", "sitl", *args]  # fmt: skip
        env = dict(os.environ, PYTHONPATH=str(REPO))
        subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, check=True)
        client.close()
        return out.read()


def main() -> int:
    arg = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    arg.add_argument("--sim-s", type=float, default=120.0, help="simulated s of the run")
    arg.add_argument("--rate", type=int, default=200, help="py-spy samples per second")
    arg.add_argument("--keep", type=Path, help="write the collapsed stacks here")
    a = arg.parse_args()
    py_spy = shutil.which("py-spy") or str(Path(sys.executable).with_name("py-spy"))
    if not Path(py_spy).exists():
        print("py-spy not found: pip install py-spy (for profiling only)", file=sys.stderr)
        return 2
    collapsed = profile(sim_s=a.sim_s, rate=a.rate, py_spy=py_spy)
    if a.keep:
        a.keep.write_text(collapsed, encoding="utf-8")
    parts, total = shares(collapsed)
    print(f"remus-sitl flying + recording, --speedup max, {a.sim_s:g} s simulated: "
          f"{total} samples in the run loop")  # fmt: skip
    for name, n in parts.most_common():
        print(f"{name:32s} {100.0 * n / max(total, 1):5.1f} %")
    print(f'machine: python -m timeit "sum(range(1000))": {machine_figure()}')
    return 0


if __name__ == "__main__":
    sys.exit(main())
