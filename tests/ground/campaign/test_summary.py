"""Pass rates with Wilson intervals, and the terminal summary."""

from __future__ import annotations

import math

import pytest

from ground.campaign.summary import summary_text, wilson

#: Published 95 % Wilson intervals (Brown, Cai & DasGupta 2001; any statistics table).
TOL = 5e-4


@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    [
        (0, 10, 0.0, 0.2775),
        (5, 10, 0.2366, 0.7634),
        (10, 10, 0.7225, 1.0),
        (93, 100, 0.8626, 0.9657),
    ],
)
def test_wilson_matches_published_intervals(k: int, n: int, low: float, high: float) -> None:
    r = wilson(k, n)
    assert r.low == pytest.approx(low, abs=TOL), f"want low {low} got {r.low:.4f} for {k}/{n}"
    assert r.high == pytest.approx(high, abs=TOL), f"want high {high} got {r.high:.4f}"
    assert r.low <= r.p <= r.high


def test_no_runs_is_no_rate() -> None:
    r = wilson(0, 0)
    assert math.isnan(r.p)
    assert r.text() == "-"


def test_the_summary_shows_rates_and_percentiles() -> None:
    manifest = {
        "campaign": "c", "runs": 4, "steps": ["dive"],
        "checks": [{"key": "check.1", "name": "depth 3 m"}],
        "metrics": ["step.1.depth_m.settling_s"],
    }  # fmt: skip
    cols = {"run": [0, 1, 2, 3], "passed": [True, True, False, False],
            "error": ["", "", "", "boom"], "check.1.passed": [True, True, False, False],
            "step.1.depth_m.settling_s": [1.0, 2.0, math.inf, math.nan]}  # fmt: skip
    text = summary_text(cols, manifest)
    assert "c: 4 of 4 runs, 1 error(s)" in text
    assert "passed every check: 2 of 4" in text
    assert "2/3" in text, "a run that raised does not count for a check"
    line = next(s for s in text.splitlines() if "settling_s" in s)
    assert "never" in line, f"want p95 never got {line!r}"
    assert line.split()[-1] == "3", f"want n 3 got {line!r}"
