"""sitl/gym/tasks.py: plans, references, the reward's terms, the one angle wrap."""

from __future__ import annotations

import math

import numpy as np

from autopilot.angles import ssa as ssa_scalar
from autopilot.state import I_DS, I_PSI, I_U, I_X, I_Y, I_Z, N_STATE
from sitl.gym.tasks import (
    ACCEPT_M,
    DEPTH_HIGH_M,
    DEPTH_LOW_M,
    TASKS,
    W_FIN,
    W_PSI,
    W_U,
    W_XT,
    W_Z,
    Refs,
    ssa,
    surge_through_water,
)  # fmt: skip
from sitl.ocean.layout import N_EST

FIN_MAX = math.radians(13.6)


def _refs(task, plan, s0):
    refs = Refs(1, segments=task.segments(task.episode_s), waypoints=task.n_waypoints)
    refs.load(0, plan, s0=s0, speed_m_s=1.5)
    est = np.zeros((1, N_EST))
    est[0, :N_STATE] = s0
    task.refresh(refs, t=np.zeros(1), est=est, s=s0[None, :])
    return refs, est


def _state(**kw):
    s = np.zeros(N_STATE)
    for k, v in kw.items():
        s[{"u": I_U, "z": I_Z, "psi": I_PSI, "x": I_X, "y": I_Y, "ds": I_DS}[k]] = v
    return s


def test_the_array_wrap_is_the_autopilots_bit_for_bit():
    a = np.random.default_rng(0).uniform(-50.0, 50.0, 10_000)
    assert np.array_equal(ssa(a), [ssa_scalar(float(x)) for x in a])


def test_plans_stay_in_their_ranges_and_follow_the_seed():
    for name, task in TASKS.items():
        p1 = task.plan(np.random.default_rng(1), episode_s=task.episode_s)
        p2 = task.plan(np.random.default_rng(1), episode_s=task.episode_s)
        assert np.array_equal(p1.depths_m, p2.depths_m), name
        assert np.array_equal(p1.waypoints, p2.waypoints), name
        depths = p1.waypoints[:, 2] if task.n_waypoints else p1.depths_m
        assert np.all((depths >= DEPTH_LOW_M) & (depths <= DEPTH_HIGH_M)), f"{name}: {depths}"
    depth = TASKS["depth"].plan(np.random.default_rng(2), episode_s=180.0)
    steps = np.abs(np.diff(np.concatenate([[depth.depth_m], depth.depths_m])))
    assert np.all(steps >= 2.0 - 1e-9), f"want depth steps of at least 2 m got {steps}"


def test_the_cost_is_zero_on_the_references_and_adds_its_weighted_terms():
    task = TASKS["heading"]
    plan = task.plan(np.random.default_rng(3), episode_s=task.episode_s)
    s0 = _state(u=1.5, z=plan.depth_m, psi=plan.headings_rad[0])
    refs, _ = _refs(task, plan, s0)
    still = np.zeros((1, 3))
    assert task.cost(refs, s=s0[None, :], vc=still, fin_max=FIN_MAX)[0] == 0.0
    off = _state(u=1.0, z=plan.depth_m + 2.0, psi=plan.headings_rad[0] + 0.1, ds=FIN_MAX)
    want = W_Z * 2.0 + W_PSI * 0.1 + W_U * 0.5 + W_FIN * 1.0
    got = task.cost(refs, s=off[None, :], vc=still, fin_max=FIN_MAX)[0]
    assert math.isclose(got, want, rel_tol=1e-9), f"want {want} got {got}"
    flow = np.array([[0.5 * math.cos(s0[I_PSI]), 0.5 * math.sin(s0[I_PSI]), 0.0]])
    assert math.isclose(surge_through_water(s0[None, :], flow)[0], 1.0), "u through the water"


def test_waypoints_advance_on_the_estimate_and_pay_progress_and_the_bonus():
    task = TASKS["waypoint"]
    plan = task.plan(np.random.default_rng(4), episode_s=task.episode_s)
    s0 = _state(u=1.5, z=plan.depth_m, psi=plan.heading_rad)
    refs, est = _refs(task, plan, s0)
    wp = plan.waypoints[0]
    along = np.hypot(wp[0], wp[1])
    half = _state(x=0.5 * wp[0], y=0.5 * wp[1], z=wp[2])
    assert math.isclose(task.progress(refs, s=half[None, :])[0], 0.5 * along, rel_tol=1e-9)
    cost = task.cost(refs, s=half[None, :], vc=np.zeros((1, 3)), fin_max=FIN_MAX)[0]
    assert math.isclose(cost, W_U * 1.5, rel_tol=1e-9), "on the leg at depth: the speed term"
    near = est.copy()
    near[0, I_X], near[0, I_Y] = wp[0] - 0.5 * ACCEPT_M, wp[1]
    reached = task.refresh(refs, t=np.ones(1), est=near, s=half[None, :])
    assert reached[0] == 1.0
    assert refs.wp_i[0] == 1
    assert refs.z_ref[0] == plan.waypoints[1, 2]
    assert not task.is_done(refs)[0]
    assert W_XT > 0.0
