from __future__ import annotations

import io
import re

from ground.runner import Runner, summary_table
from ground.scenario import parse

PLAN = {
    "scenario": {"name": "fake-dive"},
    "step": [
        {
            "at_s": 0.0, "arm": True, "mode": "GUIDED", "rpm": 3000.0, "depth_m": 4.0,
            "expect": [{"field": "depth_m", "near": 4.0, "tol": 0.1, "within_s": 20.0,
                        "hold_s": 1.0}],
        },
        {
            "at_s": 25.0, "heading_deg": 90.0,
            "expect": [{"field": "heading_deg", "near": 90.0, "tol": 0.5, "within_s": 20.0},
                       {"field": "depth_m", "near": 40.0, "tol": 0.1, "within_s": 1.0,
                        "name": "impossible"}],
        },
        {"at_s": 50.0, "arm": False},
    ],
}  # fmt: skip


def test_runner_reports_pass_and_fail(fake, tmp_path):
    vehicle, fv = fake
    out = io.StringIO()
    report = Runner(vehicle, parse(PLAN, tmp_path / "x.toml"), out=out).run()
    by_name = {r.what: r for r in report.results}
    assert by_name["depth_m 4 (± 0.1) within 20 s, held 1 s"].passed
    assert by_name["heading_deg 90 (± 0.5, wrapped) within 20 s"].passed
    failed = by_name["impossible"]
    assert not failed.passed
    assert re.search(r"want depth_m 40 \(± 0.1\) got (3\.9|4)", failed.detail)
    assert not report.passed
    assert fv.rpm_ref == 3000.0
    assert not fv.armed
    text = out.getvalue()
    assert "ok   depth 4 m" in text
    assert "FAIL impossible" in text
    table = summary_table(report)
    assert table.endswith("fake-dive: 1 of 3 FAILED")


def test_runner_starts_steps_at_their_sim_time(fake, tmp_path):
    vehicle, _ = fake
    plan = {"scenario": {"name": "t"}, "step": [{"at_s": 0.0, "arm": True},
                                                {"at_s": 10.0, "arm": False}]}  # fmt: skip
    out = io.StringIO()
    start = vehicle.time_boot_s
    Runner(vehicle, parse(plan, tmp_path / "t.toml"), out=out).run()
    elapsed = vehicle.time_boot_s - start
    assert elapsed >= 10.0, f"want >= 10 s of sim time got {elapsed:.2f} s"
    assert "[t=  10." in out.getvalue() or "[t=  1" in out.getvalue()
