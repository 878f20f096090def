"""Gymnasium environments of the REMUS 100 on the simulation core (``remus-sitl[gym]``).

Importing this package registers (once) with Gymnasium::

    remus-sitl/DepthTracking-v0      depth steps, holding heading and speed
    remus-sitl/HeadingTracking-v0    heading steps, holding depth and speed
    remus-sitl/WaypointFollowing-v0  four waypoints at depth

each with a vector entry point (``gymnasium.make_vec(..., vectorization_mode=
"vector_entry_point")``: ``RemusVectorEnv``, K vehicles in one compiled call). Example::

    import gymnasium, sitl.gym
    env = gymnasium.make("remus-sitl/DepthTracking-v0", action="setpoints")
    obs, info = env.reset(seed=0)

Actions, observations, rewards, terminations and options: ``sitl.gym.layout``,
``sitl.gym.tasks``, ``sitl.gym.config``; baselines in ``sitl.gym.baselines``; flying a policy
on the MAVLink vehicle in ``sitl.gym.fly``. The vehicle's notices (``Bottom contact ...``) go to
the ``sitl`` logger, which gets a ``NullHandler`` here, as a library's should: configure
logging to see them.
"""

from __future__ import annotations

import logging

import gymnasium

from sitl.gym.dispersion import (
    DEFAULT_DISPERSION,
    Choice,
    Dispersion,
    EpisodeDraw,
    Fixed,
    Normal,
    Uniform,
)  # fmt: skip
from sitl.gym.env import RemusEnv
from sitl.gym.episode import Reason
from sitl.gym.vector import RemusVectorEnv

#: Environment id -> task.
ENV_IDS = {
    "remus-sitl/DepthTracking-v0": "depth",
    "remus-sitl/HeadingTracking-v0": "heading",
    "remus-sitl/WaypointFollowing-v0": "waypoint",
}


def register_envs() -> None:
    """Register the environments with Gymnasium (idempotent; done when the package loads)."""
    for env_id, task in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point="sitl.gym.env:RemusEnv",
                               vector_entry_point="sitl.gym.vector:RemusVectorEnv",
                               kwargs={"task": task})  # fmt: skip


register_envs()
logging.getLogger("sitl").addHandler(logging.NullHandler())

__all__ = [
    "DEFAULT_DISPERSION",
    "ENV_IDS",
    "Choice",
    "Dispersion",
    "EpisodeDraw",
    "Fixed",
    "Normal",
    "Reason",
    "RemusEnv",
    "RemusVectorEnv",
    "Uniform",
    "register_envs",
]
