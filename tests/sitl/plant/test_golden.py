"""A fixed 30 s open-loop run compared with the committed golden trajectory (atol 1e-6)."""

import sys
from pathlib import Path

import numpy as np

from sitl.plant import load_vehicle

sys.path.insert(0, str(Path(__file__).parent))
from golden import rollout

ATOL = 1e-6
GOLDEN = Path(__file__).with_name("golden_open_loop.csv")


def test_open_loop_run_matches_the_golden_file() -> None:
    want = np.loadtxt(GOLDEN, delimiter=",")
    got = rollout(load_vehicle())
    assert got.shape == want.shape
    err = np.abs(got - want)
    if err.max() > ATOL:
        names = GOLDEN.read_text().splitlines()[0].lstrip("# ").split(",")
        worst = np.argsort(err.max(axis=0))[::-1][:3]
        lines = [
            f"{names[c]}: want {want[r, c]:.9g} got {got[r, c]:.9g} at t={want[r, 0]:.1f} s"
            for c in worst
            for r in [int(np.argmax(err[:, c]))]
        ]
        raise AssertionError("golden trajectory differs (atol 1e-6):\n" + "\n".join(lines))
