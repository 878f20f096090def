"""Environment steps per second: one environment, K separate ones, and the vector environment.

    python benchmarks/gym_step.py [--rounds 5] [--steps 60]

Every row is one Gymnasium environment id with its default options (the coastal survey's
currents, seafloor and sensors, the campaigns' dispersion, 0.1 s actions = 10 plant steps),
stepped with a constant action (cruise: fins neutral, 1500 rpm; setpoints: 15 m, north,
1.5 m/s), episodes autoresetting as they end. Side by side in one run, interleaved, best of
``--rounds`` (CPU time of this process):

* ``gymnasium.make`` (one ``RemusEnv``: the ``Simulation`` the MAVLink vehicle wraps);
* K separate environments: ``gymnasium.make_vec(..., vectorization_mode="sync")``, Gymnasium's
  ``SyncVectorEnv`` of K ``RemusEnv``;
* the vector environment: ``make_vec(..., vectorization_mode="vector_entry_point")``, K
  vehicles in one compiled call (``RemusVectorEnv``), for K = 1, 16, 64, 256.

Target (issue 19): the vector environment at least 10x the env-steps/s of K separate
environments, same K, same run.
"""

from __future__ import annotations

import argparse
import math
import sys

import _harness  # noqa: F401 (puts this checkout first on sys.path)
import gymnasium
import numpy as np
from _timing import Rows, interleaved, machine_figure

import sitl.gym  # noqa: F401 (registers the environments)

IDS = ("remus-sitl/DepthTracking-v0", "remus-sitl/WaypointFollowing-v0")
KS = (1, 16, 64, 256)
SYNC_KS = (16, 64)
TARGET_K = 64
TARGET_RATIO = 10.0
ACTION = {"actuators": (0.0, 0.0, 0.25), "setpoints": (0.0, 0.0, -0.5)}


def _single(env_id: str, action: str):  # type: ignore[no-untyped-def]
    env = gymnasium.make(env_id, action=action)
    env.reset(seed=0)
    a = np.array(ACTION[action], dtype=np.float32)

    def run(n: int) -> None:
        for _ in range(n):
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()

    return run


def _vector(env_id: str, action: str, k: int, mode: str):  # type: ignore[no-untyped-def]
    env = gymnasium.make_vec(env_id, num_envs=k, vectorization_mode=mode, action=action)
    env.reset(seed=0)
    a = np.tile(np.array(ACTION[action], dtype=np.float32), (k, 1))

    def run(n: int) -> None:  # n env-steps (n / k vector steps)
        for _ in range(max(1, n // k)):
            env.step(a)

    return run


def rows(env_id: str, action: str, steps: int) -> Rows:
    out: Rows = {"gymnasium.make (one env)": (_single(env_id, action), steps)}
    for k in SYNC_KS:
        out[f"K={k} separate envs (sync)"] = (_vector(env_id, action, k, "sync"), steps)
    for k in KS:
        n = max(steps, 4 * k)
        out[f"vector env K={k}"] = (_vector(env_id, action, k, "vector_entry_point"), n)
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--steps", type=int, default=60, help="env-steps per row and round (min)")
    args = p.parse_args(argv)
    ok = True
    for env_id in IDS:
        for action in ("actuators", "setpoints"):
            print(f"\n{env_id}, action={action}: env-steps/s (best of {args.rounds}, CPU time)")
            best = interleaved(rows(env_id, action, args.steps), args.rounds)
            rate = {name: 1e6 / us for name, us in best.items()}
            sync = rate[f"K={TARGET_K} separate envs (sync)"]
            for name, r in rate.items():
                print(f"  {name:32s} {r:10.0f}   x sync K={TARGET_K}: {r / sync:6.2f}")
            ratio = rate[f"vector env K={TARGET_K}"] / sync
            verdict = "PASSES" if ratio >= TARGET_RATIO else "MISSES"
            ok &= ratio >= TARGET_RATIO and math.isfinite(ratio)
            print(f"  target vector K={TARGET_K} >= {TARGET_RATIO:g}x K={TARGET_K} separate envs: "
                  f"{ratio:.1f}x, {verdict}")  # fmt: skip
    print(f'\nmachine: python -m timeit "sum(range(1000))": {machine_figure()}')
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
