"""The three tasks: reference plans, observations, rewards. Vectorised over K vehicles.

Each task draws a plan per episode (initial depth and heading, the reference schedule or the
waypoints) from the episode's generator, and then works on arrays with one row per vehicle
(``Refs``), so the single environment (K = 1) and the vector environment run the same code.

Reward per action, from the truth (the simulator's state, not the estimate), over the time
the action ran (T, s):

    r = -T (W_Z |z - z_ref| + W_PSI |ssa(psi - psi_ref)| + W_U |u_r - u_ref|
            + W_FIN ((delta_s / fin_max)^2 + (delta_r / fin_max)^2))

with u_r the surge speed through the water and delta the fin angles (the actuator states).
WaypointFollowing replaces the heading term by W_XT |cross-track error| of the leg and adds
W_PROGRESS times the progress along the leg (m) and WAYPOINT_BONUS per waypoint reached.
An episode that ends in a failure (broach, bottom contact, plant fault) adds
``-FAIL_COST_PER_S`` times the time left, more than random actions cost per second, so
ending early does not pay even a policy that has learnt nothing yet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.state import I_DR, I_DS, I_PSI, I_THETA, I_U, I_X, I_Y, I_Z
from sitl.gym.layout import (
    N_TRACKING,
    N_WAYPOINT,
    T_COS_HDG_ERR,
    T_DEPTH_ERR,
    T_SIN_HDG_ERR,
    T_SPEED_ERR,
    W_AHEAD,
    W_LEFT,
    W_PREV_AHEAD,
    W_PREV_STBD,
    W_STBD,
)  # fmt: skip

Vec: TypeAlias = npt.NDArray[np.float64]

#: Reward weights (per s): per m of depth error, per rad of heading error, per m/s of speed
#: error, per unit of normalised fin angle squared, per m of cross-track error.
W_Z, W_PSI, W_U, W_FIN, W_XT = 1.0, 5.0, 2.0, 0.1, 1.0
#: WaypointFollowing: reward per m of progress along the leg, and per waypoint reached.
W_PROGRESS, WAYPOINT_BONUS = 1.0, 20.0
#: Cost per second of episode left after a failure: above what random actions cost (12-65
#: per second over the baselines' seeds; the NDI autopilot 1.0-1.6), so a policy that has
#: learnt nothing yet does not learn to end its episodes early.
FAIL_COST_PER_S = 100.0
#: Depth references (m) of the depth and heading tasks and of the waypoints.
DEPTH_LOW_M, DEPTH_HIGH_M = 3.0, 20.0
#: A broach counts once the vehicle has been this deep (m): a surface start is no broach.
BROACH_ARM_DEPTH_M = 1.0
#: Waypoints: how many, leg length (m), acceptance radius on the estimate (m).
N_WAYPOINTS, LEG_MIN_M, LEG_MAX_M, ACCEPT_M = 4, 40.0, 80.0, 5.0


@dataclass(frozen=True, slots=True, kw_only=True)
class Plan:
    """One episode's task: where it starts and what it asks (SI, rad, NED).

    Attributes:
        depth_m, heading_rad: Initial depth and heading (an under-way start).
        times_s: Start time of each reference segment (s), first 0.
        depths_m, headings_rad: The references of each segment.
        waypoints: N x 3 (north m, east m, depth m), empty for the tracking tasks.
    """

    depth_m: float
    heading_rad: float
    times_s: Vec
    depths_m: Vec
    headings_rad: Vec
    waypoints: Vec


class Refs:
    """Per-vehicle task state, K rows: the plan's schedule and what it asks now."""

    def __init__(self, k: int, *, segments: int, waypoints: int) -> None:
        self.times = np.full((k, segments), np.inf)
        self.depths = np.zeros((k, segments))
        self.headings = np.zeros((k, segments))
        self.wp = np.zeros((k, max(1, waypoints), 3))
        self.n_wp = waypoints
        self.start = np.zeros((k, 2))  # the first leg's start (north, east; m)
        self.wp_i = np.zeros(k, dtype=np.int64)
        self.z_ref, self.psi_ref, self.u_ref = np.zeros(k), np.zeros(k), np.zeros(k)
        self.z_min = np.full(k, -np.inf)
        self.along = np.zeros(k)  # along-track distance on the current leg (m, truth)

    def load(self, i: int, plan: Plan, *, s0: Vec, speed_m_s: float) -> None:
        """Row i starts ``plan`` from the true state ``s0``."""
        n = plan.times_s.size
        self.times[i], self.times[i, :n] = np.inf, plan.times_s
        self.depths[i, :n], self.headings[i, :n] = plan.depths_m, plan.headings_rad
        if self.n_wp:
            self.wp[i] = plan.waypoints
        self.start[i] = s0[I_X], s0[I_Y]
        self.wp_i[i] = 0
        self.u_ref[i] = speed_m_s
        self.z_min[i] = -np.inf
        self.along[i] = 0.0


def ssa(a: Vec) -> Vec:
    """``autopilot.angles.ssa`` on arrays (the same formula, bit for bit)."""
    out: Vec = (a + math.pi) % (2.0 * math.pi) - math.pi
    return out


def surge_through_water(s: Vec, vc: Vec) -> Vec:
    """U minus the current along the hull (m/s), K rows of states (K x 15) and currents (K x 3)."""
    th, psi = s[:, I_THETA], s[:, I_PSI]
    along = np.cos(th) * (np.cos(psi) * vc[:, 0] + np.sin(psi) * vc[:, 1]) - np.sin(th) * vc[:, 2]
    out: Vec = s[:, I_U] - along
    return out


class Task:
    """A tracking task: depth, heading and speed references (subclasses set the schedule)."""

    name = "tracking"
    episode_s = 120.0
    segment_s = 60.0
    n_obs = N_TRACKING
    n_waypoints = 0

    def segments(self, episode_s: float) -> int:
        """Reference segments in an episode of ``episode_s``."""
        return max(1, math.ceil(episode_s / self.segment_s - 1e-9))

    def plan(self, rng: np.random.Generator, *, episode_s: float) -> Plan:
        """Draw an episode's plan (subclasses)."""
        raise NotImplementedError

    def refresh(self, refs: Refs, *, t: Vec, est: Vec, s: Vec) -> Vec:
        """References for the next action at times t (s, K); returns waypoints reached (K).

        Called after each action's cost (which is judged against the references in force
        during it) and at reset. Waypoints advance on the estimate: what the vehicle knows.
        """
        seg = np.sum(refs.times <= t[:, None] + 1e-9, axis=1) - 1
        rows = np.arange(t.size)
        refs.z_ref = refs.depths[rows, seg]
        refs.psi_ref = refs.headings[rows, seg]
        _arm_broach(refs, s)
        return np.zeros(t.size)

    def observe(self, refs: Refs, est: Vec, out: Vec) -> None:
        """Write the task block of the observation (K rows) from the estimate (K x N_EST)."""
        e_psi = ssa(est[:, I_PSI] - refs.psi_ref)
        out[:, T_DEPTH_ERR] = est[:, I_Z] - refs.z_ref
        out[:, T_SIN_HDG_ERR], out[:, T_COS_HDG_ERR] = np.sin(e_psi), np.cos(e_psi)
        out[:, T_SPEED_ERR] = est[:, I_U] - refs.u_ref

    def cost(self, refs: Refs, *, s: Vec, vc: Vec, fin_max: float) -> Vec:
        """Cost rate (1/s) of the true states (K x 15) in currents vc (K x 3, NED m/s)."""
        fins = (s[:, I_DS] ** 2 + s[:, I_DR] ** 2) / fin_max**2
        e_u = surge_through_water(s, vc) - refs.u_ref
        out: Vec = W_Z * np.abs(s[:, I_Z] - refs.z_ref) + W_U * np.abs(e_u) + W_FIN * fins
        return out + W_PSI * np.abs(ssa(s[:, I_PSI] - refs.psi_ref))

    def progress(self, refs: Refs, *, s: Vec) -> Vec:
        """Reward beyond the cost over the last action, before ``refresh`` (none here)."""
        return np.zeros(s.shape[0])

    def is_done(self, refs: Refs) -> npt.NDArray[np.bool_]:
        """Success: the task is complete (the tracking tasks never are)."""
        return np.zeros(refs.wp_i.size, dtype=np.bool_)


def _arm_broach(refs: Refs, s: Vec) -> None:
    """Once deeper than BROACH_ARM_DEPTH_M a vehicle broaches when its CB breaks the surface."""
    deep = s[:, I_Z] > BROACH_ARM_DEPTH_M
    refs.z_min = np.where(deep & np.isinf(refs.z_min), 0.0, refs.z_min)


class DepthTask(Task):
    """Depth steps every 60 s of 2-8 m within 3-20 m; hold the initial heading and speed."""

    name = "depth"
    episode_s = 180.0
    segment_s = 60.0

    def plan(self, rng: np.random.Generator, *, episode_s: float) -> Plan:
        """Initial depth and heading, then a depth step per segment."""
        n = self.segments(episode_s)
        z0, psi0 = rng.uniform(DEPTH_LOW_M, DEPTH_HIGH_M), rng.uniform(-math.pi, math.pi)
        depths, z = np.empty(n), z0
        for j in range(n):
            step = rng.uniform(2.0, 8.0) * (1.0 if rng.random() < 0.5 else -1.0)
            z = z + step if DEPTH_LOW_M <= z + step <= DEPTH_HIGH_M else z - step
            depths[j] = min(max(z, DEPTH_LOW_M), DEPTH_HIGH_M)
        return Plan(depth_m=z0, heading_rad=psi0, times_s=_times(n, self.segment_s),
                    depths_m=depths, headings_rad=np.full(n, psi0),
                    waypoints=np.zeros((0, 3)))  # fmt: skip


class HeadingTask(Task):
    """Heading steps every 30 s of 30-90 deg either way; hold the initial depth and speed."""

    name = "heading"
    episode_s = 120.0
    segment_s = 30.0

    def plan(self, rng: np.random.Generator, *, episode_s: float) -> Plan:
        """Initial depth and heading, then a heading step per segment."""
        n = self.segments(episode_s)
        z0, psi0 = rng.uniform(5.0, 15.0), rng.uniform(-math.pi, math.pi)
        headings, psi = np.empty(n), psi0
        for j in range(n):
            step = rng.uniform(math.pi / 6.0, math.pi / 2.0)
            psi = float(ssa(np.array(psi + (step if rng.random() < 0.5 else -step))))
            headings[j] = psi
        return Plan(depth_m=z0, heading_rad=psi0, times_s=_times(n, self.segment_s),
                    depths_m=np.full(n, z0), headings_rad=headings,
                    waypoints=np.zeros((0, 3)))  # fmt: skip


class WaypointTask(Task):
    """Four waypoints 40-80 m apart, turns up to 90 deg, depths 3-15 m, 5 m acceptance."""

    name = "waypoint"
    episode_s = 300.0
    segment_s = math.inf
    n_obs = N_WAYPOINT
    n_waypoints = N_WAYPOINTS

    def segments(self, episode_s: float) -> int:
        """One segment: the references follow the waypoints."""
        return 1

    def plan(self, rng: np.random.Generator, *, episode_s: float) -> Plan:
        """Initial depth and heading, then the waypoints from the start (0, 0)."""
        z0, psi0 = rng.uniform(3.0, 15.0), rng.uniform(-math.pi, math.pi)
        wp, north, east, course = np.empty((N_WAYPOINTS, 3)), 0.0, 0.0, psi0
        for j in range(N_WAYPOINTS):
            turn = math.pi / 4.0 if j == 0 else math.pi / 2.0
            course += rng.uniform(-turn, turn)
            leg = rng.uniform(LEG_MIN_M, LEG_MAX_M)
            north, east = north + leg * math.cos(course), east + leg * math.sin(course)
            wp[j] = north, east, rng.uniform(3.0, 15.0)
        return Plan(depth_m=z0, heading_rad=psi0, times_s=np.zeros(1), depths_m=np.zeros(1),
                    headings_rad=np.zeros(1), waypoints=wp)  # fmt: skip

    def _legs(self, refs: Refs) -> tuple[Vec, Vec]:
        """Start and end (K x 2, north/east m) of each vehicle's current leg."""
        rows = np.arange(refs.wp_i.size)
        i = np.minimum(refs.wp_i, refs.n_wp - 1)
        end = refs.wp[rows, i, :2]
        prev = refs.wp[rows, np.maximum(i - 1, 0), :2]
        return np.where((i == 0)[:, None], refs.start, prev), end

    def refresh(self, refs: Refs, *, t: Vec, est: Vec, s: Vec) -> Vec:
        """Advance waypoints the estimate has reached; depth and bearing of the current one."""
        _arm_broach(refs, s)
        _, end = self._legs(refs)
        d = np.hypot(end[:, 0] - est[:, I_X], end[:, 1] - est[:, I_Y])
        reached = (d <= ACCEPT_M) & (refs.wp_i < refs.n_wp)
        refs.wp_i = refs.wp_i + reached
        start, end = self._legs(refs)
        rows = np.arange(t.size)
        refs.z_ref = refs.wp[rows, np.minimum(refs.wp_i, refs.n_wp - 1), 2]
        refs.psi_ref = np.arctan2(end[:, 1] - est[:, I_Y], end[:, 0] - est[:, I_X])
        refs.along = np.where(reached, _along(start, end, s), refs.along)
        out: Vec = reached.astype(np.float64)
        return out

    def observe(self, refs: Refs, est: Vec, out: Vec) -> None:
        """The tracking block, then both ends of the leg in the heading frame and what is left."""
        super().observe(refs, est, out)
        start, end = self._legs(refs)
        c, s_ = np.cos(est[:, I_PSI]), np.sin(est[:, I_PSI])
        for (ahead, stbd), p in (((W_AHEAD, W_STBD), end), ((W_PREV_AHEAD, W_PREV_STBD), start)):
            dn, de = p[:, 0] - est[:, I_X], p[:, 1] - est[:, I_Y]
            out[:, ahead], out[:, stbd] = c * dn + s_ * de, -s_ * dn + c * de
        out[:, W_LEFT] = (refs.n_wp - refs.wp_i) / refs.n_wp

    def cost(self, refs: Refs, *, s: Vec, vc: Vec, fin_max: float) -> Vec:
        """Depth, speed and fin terms, and the cross-track error of the leg (truth)."""
        fins = (s[:, I_DS] ** 2 + s[:, I_DR] ** 2) / fin_max**2
        e_u = surge_through_water(s, vc) - refs.u_ref
        start, end = self._legs(refs)
        out: Vec = W_Z * np.abs(s[:, I_Z] - refs.z_ref) + W_U * np.abs(e_u) + W_FIN * fins
        return out + W_XT * np.abs(_cross(start, end, s))

    def progress(self, refs: Refs, *, s: Vec) -> Vec:
        """W_PROGRESS times the progress along the current leg since the last action (m)."""
        start, end = self._legs(refs)
        along = _along(start, end, s)
        out: Vec = W_PROGRESS * (along - refs.along)
        refs.along = along
        return out

    def is_done(self, refs: Refs) -> npt.NDArray[np.bool_]:
        """Every waypoint reached."""
        out: npt.NDArray[np.bool_] = refs.wp_i >= refs.n_wp
        return out


def _times(n: int, segment_s: float) -> Vec:
    """Start times of n segments (s)."""
    out: Vec = np.arange(n, dtype=np.float64) * segment_s
    return out


def _unit(start: Vec, end: Vec) -> Vec:
    d = end - start
    n = np.hypot(d[:, 0], d[:, 1])
    out: Vec = d / np.maximum(n, 1e-9)[:, None]
    return out


def _along(start: Vec, end: Vec, s: Vec) -> Vec:
    t = _unit(start, end)
    out: Vec = (s[:, I_X] - start[:, 0]) * t[:, 0] + (s[:, I_Y] - start[:, 1]) * t[:, 1]
    return out


def _cross(start: Vec, end: Vec, s: Vec) -> Vec:
    t = _unit(start, end)
    out: Vec = -(s[:, I_X] - start[:, 0]) * t[:, 1] + (s[:, I_Y] - start[:, 1]) * t[:, 0]
    return out


#: The tasks by name: ``RemusEnv(task=...)``.
TASKS: dict[str, Task] = {
    "depth": DepthTask(), "heading": HeadingTask(), "waypoint": WaypointTask(),
}  # fmt: skip
