from __future__ import annotations

import math
from pathlib import Path

import pytest

from ground.conditions import Below, Near, NearAngle
from ground.errors import ScenarioError
from ground.scenario import load, parse

ROOT = Path(__file__).resolve().parents[2]

GOOD = """
[scenario]
name = "t"

[[step]]
at_s = 0
arm = true
mode = "GUIDED"
depth_m = 2

  [[step.expect]]
  field = "depth_m"
  near = 2
  tol = 0.1
  within_s = 10
  hold_s = 1

[[step]]
at_s = 11
heading_deg = 350
  [[step.expect]]
  field = "heading_deg"
  near = 350
  tol = 1
  within_s = 10
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "s.toml"
    path.write_text(text)
    return path


def test_paper_scenario_loads():
    plan = load(ROOT / "scenarios" / "paper.toml")
    assert plan.name == "paper"
    first = plan.steps[0]
    assert ("rpm", 5000.0) in first.actions
    assert ("mode", "GUIDED") in first.actions
    depth = plan.steps[1].expects[0]
    assert depth.condition == Near(15.0, 0.1)
    assert depth.within_s == 15.0


#: scenarios/coastal_survey.toml's bound is 2 drms rounded to 0.1 m.
BOUND_ROUNDING_M = 0.05


def test_coastal_survey_bound_is_twice_the_predicted_error():
    from sitl.ocean import load_environment, predicted_error  # the prediction the file cites

    plan = load(ROOT / "scenarios" / "coastal_survey.toml")
    assert "--environment" in plan.sitl_args
    actions = dict(plan.steps[0].actions)
    (check,) = [e for s in plan.steps for e in s.expects if e.field == "nav_error_m"]
    assert isinstance(check.condition, Below)
    env = load_environment("coastal_survey")
    assert env.sensors is not None
    p = predicted_error(env.sensors, env.navigation, distance_m=1000.0, speed_m_s=1.5,
                        heading_rad=math.radians(actions["heading_deg"]))  # fmt: skip
    want = 2.0 * p.drms_m
    assert abs(check.condition.limit - want) <= BOUND_ROUNDING_M, (
        f"want the bound 2 drms = {want:.2f} m (+- {BOUND_ROUNDING_M}) got {check.condition.limit}"
    )


def test_good_file_and_angle_fields(tmp_path):
    plan = load(write(tmp_path, GOOD))
    assert [a for a, _ in plan.steps[0].actions] == ["arm", "mode", "depth_m"]
    assert plan.steps[1].expects[0].condition == NearAngle(350.0, 1.0)
    assert plan.steps[0].expects[0].name == "depth_m 2 (± 0.1) within 10 s, held 1 s"


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (("at_s = 11", "at_s = 5"), r"step\[1\]\.at_s: 5 s is before step\[0\] ends .* = 11 s\)"),
        (("depth_m = 2", "depth_m = 'two'"), r"step\[0\]\.depth_m: want a finite number"),
        (("depth_m = 2", "dpeth_m = 2"), r"step\[0\]\.dpeth_m: unknown key"),
        (("tol = 0.1", "tol = -1"), r"step\[0\]\.expect\[0\]\.tol: want >= 0"),
        (('field = "depth_m"', 'field = "depth"'), r"step\[0\]\.expect\[0\]\.field: want a tel"),
        (("within_s = 10\n  hold_s", "hold_s"), r"step\[0\]\.expect\[0\]\.within_s: required"),
        (("near = 2\n", "near = 2\n  above = 1\n"), r"exactly one of near / above"),
        (('name = "t"', ""), r"scenario\.name: required"),
        (("arm = true", "arm = 1"), r"step\[0\]\.arm: want true or false"),
        (
            ('mode = "GUIDED"', 'mode = "GUIDE"'),
            r"step\[0\]\.mode: unknown mode 'GUIDE' \(known: STABILIZE, .*GUIDED",
        ),
        (
            ("arm = true", 'arm = true\nmission_upload = "none.waypoints"'),
            r"step\[0\]\.mission_upload: .*none\.waypoints: \[Errno 2\] No such file",
        ),
        (
            ("arm = true", 'arm = true\nmission_upload = "s.toml"'),
            r"step\[0\]\.mission_upload: .*s\.toml: Unsupported waypoint format",
        ),
        (
            ("arm = true", 'arm = true\nmission_upload = "none.plan"'),
            r"step\[0\]\.mission_upload: .*none\.plan: \[Errno 2\] No such file",
        ),
        (("arm = true", "arm = true\nparams = 3"), r"step\[0\]\.params: want a table, got int"),
        (("arm = true", "arm = true\nparams = {}"), r"step\[0\]\.params: want at least one"),
        (
            ("arm = true", 'arm = true\nparams = { SIM_LEAK = "on" }'),
            r"step\[0\]\.params\.SIM_LEAK: want a finite number, got 'on'",
        ),
        (
            ("arm = true", "arm = true\nparams = { A_NAME_LONGER_THAN_16 = 1 }"),
            r"step\[0\]\.params\.A_NAME_LONGER_THAN_16: want a parameter name of 1 to 16",
        ),
    ],
)
def test_errors_name_the_key_path(tmp_path, edit, message):
    old, new = edit
    assert old in GOOD
    path = write(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(ScenarioError, match=message):
        load(path)


def test_mode_names_and_mission_files_that_load(tmp_path):
    (tmp_path / "m.waypoints").write_text(
        "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t33.81\t-118.39\t0\t1\n"
    )
    path = write(
        tmp_path,
        GOOD.replace('mode = "GUIDED"', 'mode = "depth-hold"\nmission_upload = "m.waypoints"'),
    )
    actions = dict(load(path).steps[0].actions)
    assert actions["mode"] == "depth-hold", "want the name kept as written (the vehicle's echo)"
    assert actions["mission_upload"] == str(tmp_path / "m.waypoints")


def test_toml_syntax_and_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match=r"s\.toml: .*line"):
        load(write(tmp_path, "[scenario\nname="))
    with pytest.raises(ScenarioError, match=r"nope\.toml: No such file"):
        load(tmp_path / "nope.toml")
    (tmp_path / "bin.toml").write_bytes(b"\xff\xfe[scenario]")
    with pytest.raises(ScenarioError, match=r"bin\.toml: .*utf-8"):
        load(tmp_path / "bin.toml")


def _goto_plan(goto: dict) -> dict:
    return {"scenario": {"name": "g"}, "step": [{"at_s": 0.0, "goto": goto}]}


def test_goto_of_home_and_at_lat_lon(tmp_path):
    plan = parse(_goto_plan({"north_m": 40, "east_m": -5, "depth_m": 3, "radius_m": 20}),
                 tmp_path / "g.toml")  # fmt: skip
    ((key, goto),) = plan.steps[0].actions
    assert key == "goto"
    assert (goto.point, goto.of_home, goto.depth_m, goto.radius_m) == ((40.0, -5.0), True, 3.0,
                                                                       20.0)  # fmt: skip
    assert goto.describe() == "goto 40 m N, -5 m E of home at 3 m"
    plan = parse(_goto_plan({"lat_deg": 33.8, "lon_deg": -118.4, "depth_m": 0, "speed_m_s": 1}),
                 tmp_path / "g.toml")  # fmt: skip
    ((_, goto),) = plan.steps[0].actions
    assert (goto.point, goto.of_home, goto.speed_m_s) == ((33.8, -118.4), False, 1.0)


@pytest.mark.parametrize(("goto", "message"), [
    ({"north_m": 1, "east_m": 1}, r"step\[0\]\.goto\.depth_m: required"),
    ({"north_m": 1, "depth_m": 1}, r"step\[0\]\.goto: want lat_deg and lon_deg, or north_m"),
    ({"north_m": 1, "east_m": 1, "lat_deg": 1, "lon_deg": 1, "depth_m": 1},
     r"step\[0\]\.goto: want lat_deg and lon_deg, or north_m"),
    ({"lat_deg": 91, "lon_deg": 1, "depth_m": 1},
     r"step\[0\]\.goto: lat/lon 91, 1 outside \+-90 / \+-180 deg"),
    ({"north_m": 1, "east_m": 1, "depth_m": -1},
     r"step\[0\]\.goto: depth_m must be >= 0 \(positive down\), got -1"),
    ({"north_m": 1, "east_m": 1, "depth_m": 1, "speed_m_s": 0},
     r"step\[0\]\.goto: speed_m_s must be > 0, got 0"),
    ({"north_m": "x", "east_m": 1, "depth_m": 1}, r"step\[0\]\.goto\.north_m: want a finite"),
    ({"north": 1, "east_m": 1, "depth_m": 1}, r"step\[0\]\.goto\.north: unknown key"),
])  # fmt: skip
def test_goto_errors_name_the_key_path(tmp_path, goto, message):
    with pytest.raises(ScenarioError, match=message):
        parse(_goto_plan(goto), tmp_path / "g.toml")


def test_params_are_set_first_in_their_order(tmp_path):
    path = write(tmp_path, GOOD.replace(
        "arm = true", "arm = true\nparams = { FS_LEAK_ENABLE = 2, SIM_LEAK = 1 }", 1))  # fmt: skip
    step = load(path).steps[0]
    assert step.actions[0] == ("params", (("FS_LEAK_ENABLE", 2.0), ("SIM_LEAK", 1.0))), step


def test_every_shipped_scenario_loads():
    shipped = sorted((Path(__file__).parents[2] / "scenarios").glob("*.toml"))
    assert len(shipped) >= 5, f"want the shipped scenarios got {shipped}"
    for path in shipped:
        assert load(path).steps, f"want steps in {path.name}"
