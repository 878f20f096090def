"""Fly the NDI baseline of WaypointFollowing on remus-sitl over MAVLink, and compare.

    python examples/fly_on_sitl.py [--seed 3] [--steps 150]

Runs one episode in the environment, then starts ``remus-sitl --paused`` on loopback and
flies the same policy, unchanged, through ``ground.Vehicle`` in lock-step (``sitl.gym.fly``),
and prints how far the two trajectories are apart. The environment is configured as the
SITL flies today: still, bottomless water, perfect sensors, the nominal vehicle, starting
floating at home.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from autopilot.state import I_PSI, I_X, I_Y, I_Z
from ground.spawn import spawn_sitl
from sitl.gym import RemusEnv
from sitl.gym.baselines import NdiPolicy
from sitl.gym.fly import fly

OPTIONS = {"action": "setpoints", "environment": None, "dispersion": None, "start": "surface",
           "control_period_s": 0.2, "episode_s": 60.0}  # fmt: skip


def main() -> None:
    """Fly the episode both ways and print the differences."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seed", type=int, default=3)
    p.add_argument("--steps", type=int, default=150, help="actions of 0.2 s")
    args = p.parse_args()
    env = RemusEnv("waypoint", **OPTIONS)
    policy = NdiPolicy(env.config, env.task)
    obs, info = env.reset(seed=args.seed)
    policy.reset(obs)
    truth, observed = [info["truth"]], [obs]
    for _ in range(args.steps):
        obs, _, term, trunc, info = env.step(policy(obs))
        truth.append(info["truth"])
        observed.append(obs)
        if term or trunc:
            break
    truth_a = np.array(truth)
    sitl = spawn_sitl(lockstep=True)
    try:
        pilot = NdiPolicy(env.config, env.task)
        flight = fly(sitl.vehicle, pilot, config=env.config, task=env.task, seed=args.seed,
                     steps=len(truth) - 1, reset=pilot.reset)  # fmt: skip
    finally:
        sitl.stop()
    s = flight.states
    pos = np.hypot(s[:, I_X] - truth_a[:, I_X], s[:, I_Y] - truth_a[:, I_Y]).max()
    depth = np.abs(s[:, I_Z] - truth_a[:, I_Z]).max()
    psi = np.abs(np.remainder(s[:, I_PSI] - truth_a[:, I_PSI] + math.pi, 2 * math.pi) - math.pi)
    obs_d = np.abs(flight.observations - np.array(observed)).max(axis=0)
    print(f"{len(truth) - 1} actions, t = {flight.t[-1]:.1f} s, final depth {s[-1, I_Z]:.3f} m")
    print(f"largest difference SITL - environment: position {pos:.3g} m, depth {depth:.3g} m, "
          f"heading {psi.max():.3g} rad")  # fmt: skip
    print("largest observation difference per entry:", np.array2string(obs_d, precision=2))


if __name__ == "__main__":
    main()
