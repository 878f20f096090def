"""The HTML report: self-contained, every figure there; the rank statistics behind it."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from ground.campaign.report import ranks, spearman, write_report

N = 40


def test_ranks_average_ties() -> None:
    assert ranks(np.array([10.0, 30.0, 20.0, 20.0])).tolist() == [1.0, 4.0, 2.5, 2.5]


def test_spearman_of_monotonic_opposite_and_unrelated_series() -> None:
    x = np.linspace(0.0, 1.0, N)
    assert spearman(x, np.exp(3 * x)) == pytest.approx(1.0)
    assert spearman(x, -(x**3)) == pytest.approx(-1.0)
    assert abs(spearman(x, np.cos(40 * x))) < 0.3
    with_nan = np.where(np.arange(N) % 5 == 0, np.nan, x)
    assert spearman(with_nan, x) == pytest.approx(1.0), "NaN pairs are left out"
    assert math.isnan(spearman(x[:2], x[:2]))


@pytest.mark.slow
def test_the_report_is_one_file_with_every_figure(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    hydro = rng.uniform(0.8, 1.2, N)
    over = 0.1 + 0.5 * (hydro - 0.8) + rng.normal(0, 0.01, N)
    passed = over < 0.25
    settle = np.where(hydro > 1.15, math.inf, 5.0 + hydro)
    manifest = {
        "campaign": "c", "description": "d", "runs": N, "steps": ["dive"],
        "dispersions": [{"name": "plant.hydro", "unit": "x"}, {"name": "plant.mass", "unit": "x"}],
        "checks": [{"key": "check.1", "name": "depth 3 m", "field": "depth_m"}],
        "metrics": ["step.1.depth_m.overshoot", "step.1.depth_m.settling_s",
                    "step.1.depth_m.rise_s"],
    }  # fmt: skip
    cols = {
        "run": list(range(N)), "passed": passed.tolist(), "error": [""] * N,
        "failed_actions": [""] * N, "check.1.passed": passed.tolist(),
        "vehicle_warnings": ["t=9.00 s Fence <circle> breached"] * N,
        "check.1.value": over.tolist(),
        "plant.hydro": hydro.tolist(), "plant.mass": [1.0] * N,
        "step.1.depth_m.overshoot": over.tolist(), "step.1.depth_m.settling_s": settle.tolist(),
        "step.1.depth_m.rise_s": [math.nan] * N,
    }  # fmt: skip
    path = tmp_path / "report.html"
    write_report(path, cols, manifest, replay="remus-ground run s.toml --replay c.toml {run}")
    html = path.read_text()
    images = re.findall(r'<img src="data:image/png;base64,', html)
    # checks, sensitivities, the failed check's value, one scatter figure (depth step),
    # histograms
    assert len(images) == 5, f"want 5 embedded figures got {len(images)}"
    assert "Checks that some runs failed" in html
    assert 'src="http' not in html, "want a self-contained file"
    assert "<script" not in html, "want a plain file"
    failing = int((~passed).sum())
    assert html.count("--replay c.toml") == failing, "want a replay command per failing run"
    assert "the vehicle said: t=9.00 s Fence &lt;circle&gt; breached" in html, (
        "want a failing run's vehicle warnings, escaped"
    )
