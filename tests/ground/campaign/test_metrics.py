"""Step metrics measured on telemetry samples, per stepped channel of a scenario."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ground.campaign.metrics import CHANNELS, Samples, metric_columns, step_metrics_of
from ground.scenario import load, parse

SHORT = Path(__file__).with_name("data") / "short.toml"
DT_S = 0.1  # sample spacing of the synthetic telemetry
TOL_S = 1e-9


def _samples(t: np.ndarray, **channels: np.ndarray) -> Samples:
    values = np.full((len(t), len(CHANNELS)), math.nan)
    for name, y in channels.items():
        values[:, CHANNELS.index(name)] = y
    return Samples(t_s=t, values=values)


def test_the_columns_follow_the_stepped_channels() -> None:
    cols = metric_columns(load(SHORT))
    assert cols == [f"step.{j}.{ch}.{m}" for j, ch in
                    ((1, "depth_m"), (1, "heading_deg"), (2, "heading_deg"))
                    for m in ("overshoot", "rise_s", "settling_s", "steady_error")]  # fmt: skip


def test_a_first_order_depth_step_gives_its_known_metrics() -> None:
    scenario = parse({"scenario": {"name": "d"}, "step": [
        {"at_s": 0.0, "depth_m": 0.0}, {"at_s": 10.0, "depth_m": 10.0}, {"at_s": 40.0,
                                                                           "depth_m": 10.0}]},
        Path("d.toml"))  # fmt: skip
    t = np.arange(0.0, 60.0, DT_S)
    tau = 2.0
    y = np.where(t < 10.0, 0.0, 10.0 * (1.0 - np.exp(-(t - 10.0) / tau)))
    y = np.where(t >= 20.0, y + 0.5 * np.exp(-(t - 20.0)), y)  # a bump beyond the target
    got = step_metrics_of(scenario, _samples(t, depth_m=y), t0_s=0.0)
    # 10-90 % rise of a first-order lag: tau ln 9, on the 0.1 s sample grid.
    assert got["step.2.depth_m.rise_s"] == pytest.approx(tau * math.log(9), abs=DT_S)
    over = float(np.max(y[(t >= 10) & (t < 40)]) - 10.0)
    assert got["step.2.depth_m.overshoot"] == pytest.approx(over, abs=TOL_S)
    inside = np.abs(y - 10.0) <= 0.1  # the default depth band
    last_out = t[(t >= 10) & (t < 40) & ~inside][-1]
    assert got["step.2.depth_m.settling_s"] == pytest.approx(last_out - 10.0, abs=TOL_S)
    assert math.isnan(got["step.1.depth_m.rise_s"]), "0 -> 0 is a hold: no rise time"
    assert math.isnan(got["step.3.depth_m.overshoot"]), "10 -> 10 is a hold: no overshoot"
    assert got["step.3.depth_m.steady_error"] == pytest.approx(0.0, abs=1e-6)


def test_a_heading_step_across_north_is_measured_the_short_way() -> None:
    scenario = parse({"scenario": {"name": "h"}, "step": [
        {"at_s": 0.0, "heading_deg": 350.0, "expect": [
            {"field": "heading_deg", "near": 350.0, "tol": 2.0, "within_s": 5.0}]},
        {"at_s": 10.0, "heading_deg": 10.0}]}, Path("h.toml"))  # fmt: skip
    t = np.arange(0.0, 30.0, DT_S)
    y = np.where(t < 10.0, 350.0, (350.0 + 20.0 * np.clip((t - 10.0) / 5.0, 0, 1)) % 360.0)
    got = step_metrics_of(scenario, _samples(t, heading_deg=y), t0_s=0.0)
    assert got["step.2.heading_deg.rise_s"] == pytest.approx(0.8 * 5.0, abs=DT_S)
    assert got["step.2.heading_deg.overshoot"] == pytest.approx(0.0, abs=TOL_S)
    assert got["step.2.heading_deg.steady_error"] == pytest.approx(0.0, abs=TOL_S)


def test_a_turn_of_nearly_half_a_circle_is_measured_the_way_it_went() -> None:
    # From 179.9 deg the vehicle turns right through 270 to 0 (the paper's start at 185 deg,
    # drifted in a current): the samples cross the point 180 deg from the target, where
    # folding each sample about the target would flip it to the other side.
    scenario = parse({"scenario": {"name": "h"}, "step": [
        {"at_s": 0.0, "heading_deg": 0.0}]}, Path("h.toml"))  # fmt: skip
    t = np.arange(0.0, 30.0, DT_S)
    y = (179.9 + 180.1 * np.clip(t / 10.0, 0, 1)) % 360.0
    got = step_metrics_of(scenario, _samples(t, heading_deg=y), t0_s=0.0)
    assert got["step.1.heading_deg.overshoot"] == pytest.approx(0.0, abs=TOL_S), (
        f"want no overshoot got {got['step.1.heading_deg.overshoot']} deg"
    )
    assert got["step.1.heading_deg.rise_s"] == pytest.approx(0.8 * 10.0, abs=DT_S)
    assert got["step.1.heading_deg.steady_error"] == pytest.approx(0.0, abs=TOL_S)


def test_a_channel_that_never_settles_and_one_without_samples() -> None:
    scenario = parse({"scenario": {"name": "p"}, "step": [
        {"at_s": 0.0, "pitch_deg": 10.0, "speed_m_s": 2.0}]}, Path("p.toml"))  # fmt: skip
    t = np.arange(0.0, 10.0, DT_S)
    got = step_metrics_of(scenario, _samples(t, pitch_deg=np.full(len(t), 5.0)), t0_s=0.0)
    assert got["step.1.pitch_deg.settling_s"] == math.inf
    assert got["step.1.pitch_deg.steady_error"] == pytest.approx(-5.0)
    assert all(math.isnan(got[f"step.1.speed_m_s.{m}"]) for m in ("overshoot", "rise_s"))
