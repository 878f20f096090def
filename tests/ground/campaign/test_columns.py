"""A run's row: the same columns for every run, checks matched to the scenario's."""

from __future__ import annotations

import math
from pathlib import Path

from ground.campaign.columns import NAV_COLUMNS, checks_of, failure_reason, row_of, schema_of
from ground.campaign.host import NavError
from ground.campaign.plan import draw_run
from ground.campaign.spec import load_campaign
from ground.runner import Report, Result

DATA = Path(__file__).with_name("data")


def _row(report: Report | None, *, error: str = "", name: str = "small.toml") -> dict[str, object]:
    c = load_campaign(DATA / name)
    return row_of(
        c,
        draw_run(c, 1),
        report=report,
        metrics={},
        error=error,
        trace="",
        nav=NavError(max_m=3.0, rms_m=2.0, final_m=1.0),
        wall_s=1.5,
        worker="w",
    )


def _report(*results: Result) -> Report:
    return Report(scenario="short", results=results)


def test_the_schema_lists_every_column_once_in_order() -> None:
    c = load_campaign(DATA / "small.toml")
    names = [n for n, _ in schema_of(c)]
    assert names[:6] == [
        "run",
        "seed",
        "passed",
        "plant.hydro",
        "environment.current_speed_m_s",
        "environment.current_toward_deg",
    ]
    assert len(names) == len(set(names))
    assert [k.key for k in checks_of(c)] == ["check.1", "check.2"]
    assert not any(n.startswith("nav.") for n in names), "no sensors: no navigation error"
    sensed = [n for n, _ in schema_of(load_campaign(DATA / "sensors.toml"))]
    assert set(NAV_COLUMNS) <= set(sensed)


def test_checks_are_matched_and_refused_actions_are_kept_apart() -> None:
    row = _row(_report(
        Result(step="dive to 3 m", what="rpm = 5000.0", passed=False, detail="denied"),
        Result(step="dive to 3 m", what="depth 3 m", passed=True, detail="", value=2.95, t_s=8.0),
        Result(step="turn to 200", what="heading 200", passed=False, detail="want", value=190.0,
               t_s=20.0),
    ))  # fmt: skip
    assert (row["check.1.passed"], row["check.1.value"], row["check.1.t_s"]) == (True, 2.95, 8.0)
    assert (row["check.2.passed"], row["check.2.value"]) == (False, 190.0)
    assert row["failed_actions"] == "dive to 3 m: rpm = 5000.0: denied"
    assert row["passed"] is False
    assert list(row) == [n for n, _ in schema_of(load_campaign(DATA / "small.toml"))]


def test_a_run_passes_only_with_every_check_and_no_error() -> None:
    both = (
        Result(step="dive to 3 m", what="depth 3 m", passed=True, detail="", value=3.0),
        Result(step="turn to 200", what="heading 200", passed=True, detail="", value=200.0),
    )
    assert _row(_report(*both))["passed"] is True
    failed = _row(None, error="RuntimeError: boom")
    assert failed["passed"] is False
    assert failed["error"] == "RuntimeError: boom"
    assert failed["check.1.passed"] is False
    assert math.isnan(failed["check.1.value"])


def test_navigation_errors_are_in_the_row_with_sensors() -> None:
    row = _row(None, name="sensors.toml")
    assert (row["nav.error_max_m"], row["nav.error_rms_m"], row["nav.error_final_m"]) == (
        3.0,
        2.0,
        1.0,
    )


def test_the_vehicles_warnings_are_kept_once_each_at_their_first_time() -> None:
    from ground.texts import VehicleText

    texts = (VehicleText(100.0, 2, "Leak Detected"), VehicleText(100.0, 6, "Mission: 2 WP"),
             VehicleText(100.0, 2, "Leak failsafe: SURFACE"),
             VehicleText(120.0, 2, "Leak Detected"))  # fmt: skip
    row = _row(Report(scenario="short", results=(), texts=texts))
    assert row["vehicle_warnings"] == ("t=100.00 s Leak Detected; "
                                       "t=100.00 s Leak failsafe: SURFACE")  # fmt: skip
    assert _row(_report())["vehicle_warnings"] == ""


def test_a_failure_reason_names_the_error_else_the_refused_actions_and_failed_checks() -> None:
    row = {"run": 1, "error": "", "failed_actions": "", "check.1.passed": True,
           "check.2.passed": False, "check.3.passed": False}  # fmt: skip
    assert failure_reason(row) == "check 2, 3 failed"
    refused = {**row, "failed_actions": "dive: rpm = 5000.0: denied"}
    assert failure_reason(refused) == "dive: rpm = 5000.0: denied; check 2, 3 failed"
    assert failure_reason({**refused, "error": "no SITL"}) == "no SITL"
    said = {**row, "vehicle_warnings": "t=9.00 s Leak Detected"}
    assert failure_reason(said) == "check 2, 3 failed; the vehicle said: t=9.00 s Leak Detected"
