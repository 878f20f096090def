"""Scenario files: a timed list of setpoints with pass/fail checks in simulated time.

Schema (TOML; every time is simulated seconds since the scenario started)::

    [scenario]
    name = "paper"                  # required
    description = "..."             # optional
    sitl_args = ["--home", "..."]   # optional, extra SITL arguments for ``run --spawn``

    [[step]]                        # one or more, in time order
    name = "dive"                   # optional label for progress and summary
    at_s = 30.0                     # required: when the step's actions are issued
    # actions, all optional, applied in this order:
    params = { FS_LEAK_ENABLE = 2, SIM_LEAK = 1 }   # parameters set (each confirmed), first
    arm = true                      # true arms, false disarms
    mode = "GUIDED"                 # ArduSub mode name
    rpm = 5000.0                    # direct propeller command (rev/min)
    speed_m_s = 1.5                 # speed through the water
    depth_m = 15.0                  # depth, positive down
    pitch_deg = 10.0                # pitch, nose up positive
    heading_deg = 90.0              # heading, clockwise from north
    yaw_rate_deg_s = 5.0            # yaw rate, + to starboard
    goto = { north_m = 40.0, east_m = 0.0, depth_m = 5.0 }   # GUIDED goto (DO_REPOSITION):
                                    # north/east of home (m), or lat_deg/lon_deg; optional
                                    # speed_m_s and radius_m (the circle there)
    mission_upload = "survey.waypoints"   # QGC WPL 110 or .plan, relative to this file
    mission_start = true

    [[step.expect]]                 # zero or more checks, run in order after the actions
    field = "depth_m"               # a Telemetry field (ground.telemetry.Telemetry)
    near = 15.0                     # one of: near (+ tol), above, below, equals
    tol = 0.1                       # +- tolerance in the field's unit (heading_deg: wrapped)
    within_s = 15.0                 # must hold by step at_s + within_s
    hold_s = 2.0                    # optional: and keep holding this long
    name = "depth 5 -> 15 m"        # optional label

A step may not start before the previous step's checks are over
(``at_s >= previous at_s + within_s + hold_s``), so every time in the file is honest.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ground.commands import goto_problem
from ground.conditions import Above, Below, Condition, Equals, Near, NearAngle
from ground.errors import MissionError, ScenarioError
from ground.mission import load_file
from ground.telemetry import Telemetry, mode_number

ACTIONS = (
    "params", "arm", "mode", "rpm", "speed_m_s", "depth_m", "pitch_deg", "heading_deg",
    "yaw_rate_deg_s", "goto", "mission_upload", "mission_start",
)  # fmt: skip
_NUMERIC_ACTIONS = {"rpm", "speed_m_s", "depth_m", "pitch_deg", "heading_deg", "yaw_rate_deg_s"}
_ANGLE_FIELDS = {"heading_deg", "heading_target_deg"}
_EXPECT_KEYS = {"field", "near", "tol", "above", "below", "equals", "within_s", "hold_s", "name"}


@dataclass(frozen=True, slots=True, kw_only=True)
class Goto:
    """A step's goto: a point at a depth (m), its speed and circle radius if given.

    ``point`` is (lat_deg, lon_deg), or with ``of_home`` (north_m, east_m) of home.
    """

    point: tuple[float, float]
    of_home: bool
    depth_m: float
    speed_m_s: float | None = None
    radius_m: float | None = None

    def describe(self) -> str:
        """E.g. ``goto 40 m N, 0 m E of home at 5 m``."""
        a, b = self.point
        where = f"{a:g} m N, {b:g} m E of home" if self.of_home else f"{a:.7f}, {b:.7f}"
        return f"goto {where} at {self.depth_m:g} m"


@dataclass(frozen=True, slots=True, kw_only=True)
class Expect:
    """One check: ``field`` satisfies ``condition`` by ``within_s`` and holds ``hold_s``."""

    name: str
    field: str
    condition: Condition
    within_s: float
    hold_s: float

    def describe(self) -> str:
        """E.g. ``depth_m 15 (± 0.1) within 15 s, held 2 s``."""
        held = f", held {self.hold_s:g} s" if self.hold_s else ""
        return f"{self.field} {self.condition.want()} within {self.within_s:g} s{held}"


@dataclass(frozen=True, slots=True, kw_only=True)
class Step:
    """Actions issued at ``at_s`` (in ACTIONS order) and the checks that follow them."""

    name: str
    at_s: float
    actions: tuple[tuple[str, Any], ...]
    expects: tuple[Expect, ...]


@dataclass(frozen=True, slots=True, kw_only=True)
class Scenario:
    """A loaded scenario file."""

    name: str
    description: str
    sitl_args: tuple[str, ...]
    steps: tuple[Step, ...]
    path: Path


def _number(value: Any, where: str, *, minimum: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ScenarioError(f"{where}: want a finite number, got {value!r}")
    if minimum is not None and value < minimum:
        raise ScenarioError(f"{where}: want >= {minimum:g}, got {value!r}")
    return float(value)


def _table(value: Any, where: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ScenarioError(f"{where}: want a table, got {type(value).__name__}")
    return value


def _unknown(table: dict[str, Any], allowed: set[str], where: str) -> None:
    extra = sorted(set(table) - allowed)
    if extra:
        raise ScenarioError(
            f"{where}.{extra[0]}: unknown key (allowed: {', '.join(sorted(allowed))})"
        )


def _condition(raw: dict[str, Any], field: str, where: str) -> Condition:
    kinds = [k for k in ("near", "above", "below", "equals") if k in raw]
    if len(kinds) != 1:
        raise ScenarioError(f"{where}: want exactly one of near / above / below / equals")
    kind = kinds[0]
    if kind != "near" and "tol" in raw:
        raise ScenarioError(f"{where}.tol: only allowed with near")
    if kind == "near":
        if "tol" not in raw:
            raise ScenarioError(f"{where}.tol: required with near")
        target = _number(raw["near"], f"{where}.near")
        tol = _number(raw["tol"], f"{where}.tol", minimum=0.0)
        return NearAngle(target, tol) if field in _ANGLE_FIELDS else Near(target, tol)
    if kind == "equals":
        return Equals(raw["equals"])
    limit = _number(raw[kind], f"{where}.{kind}")
    return Above(limit) if kind == "above" else Below(limit)


def _expect(raw: Any, where: str) -> Expect:
    table = _table(raw, where)
    _unknown(table, _EXPECT_KEYS, where)
    field = table.get("field")
    if field not in Telemetry.field_names():
        raise ScenarioError(
            f"{where}.field: want a telemetry field ({', '.join(Telemetry.field_names())}), "
            f"got {field!r}"
        )
    if "within_s" not in table:
        raise ScenarioError(f"{where}.within_s: required")
    condition = _condition(table, field, where)
    within_s = _number(table["within_s"], f"{where}.within_s", minimum=0.0)
    hold_s = _number(table.get("hold_s", 0.0), f"{where}.hold_s", minimum=0.0)
    held = f", held {hold_s:g} s" if hold_s else ""
    default = f"{field} {condition.want()} within {within_s:g} s{held}"
    return Expect(
        name=str(table.get("name", default)),
        field=field,
        condition=condition,
        within_s=within_s,
        hold_s=hold_s,
    )


def _goto(value: Any, where: str) -> Goto:
    table = _table(value, where)
    _unknown(table, {"lat_deg", "lon_deg", "north_m", "east_m", "depth_m", "speed_m_s",
                     "radius_m"}, where)  # fmt: skip
    numbers = {k: _number(v, f"{where}.{k}") for k, v in table.items()}
    if "depth_m" not in numbers:
        raise ScenarioError(f"{where}.depth_m: required (m, positive down)")
    geo, ned = {"lat_deg", "lon_deg"} & set(numbers), {"north_m", "east_m"} & set(numbers)
    if not ((len(geo) == 2 and not ned) or (len(ned) == 2 and not geo)):
        raise ScenarioError(f"{where}: want lat_deg and lon_deg, or north_m and east_m (of home)")
    a, b = ("north_m", "east_m") if ned else ("lat_deg", "lon_deg")
    goto = Goto(point=(numbers[a], numbers[b]), of_home=bool(ned), depth_m=numbers["depth_m"],
                speed_m_s=numbers.get("speed_m_s"), radius_m=numbers.get("radius_m"))  # fmt: skip
    problem = goto_problem(depth_m=goto.depth_m, lat_lon=None if ned else goto.point,
                           speed_m_s=goto.speed_m_s, radius_m=goto.radius_m)  # fmt: skip
    if problem is not None:
        raise ScenarioError(f"{where}: {problem}")
    return goto


#: The longest parameter name MAVLink carries (PARAM_SET's param_id).
PARAM_NAME_CHARS = 16


def _params(value: Any, where: str) -> tuple[tuple[str, float], ...]:
    """``params = { NAME = value, ... }``: names as written, finite numbers."""
    table = _table(value, where)
    if not table:
        raise ScenarioError(f"{where}: want at least one NAME = value")
    out = []
    for name, v in table.items():
        if not 0 < len(name) <= PARAM_NAME_CHARS or not name.isascii():
            raise ScenarioError(f"{where}.{name}: want a parameter name of 1 to "
                                f"{PARAM_NAME_CHARS} ASCII characters")  # fmt: skip
        out.append((name, _number(v, f"{where}.{name}")))
    return tuple(out)


def _action(key: str, value: Any, where: str, base: Path) -> Any:
    if key in _NUMERIC_ACTIONS:
        return _number(value, where)
    if key == "params":
        return _params(value, where)
    if key == "goto":
        return _goto(value, where)
    if key in ("arm", "mission_start"):
        if not isinstance(value, bool):
            raise ScenarioError(f"{where}: want true or false, got {value!r}")
        return value
    if not isinstance(value, str) or not value:
        raise ScenarioError(f"{where}: want a non-empty string, got {value!r}")
    if key == "mode":
        try:
            mode_number(value)
        except ValueError as exc:
            raise ScenarioError(f"{where}: {exc}") from None
        return value
    path = (base / value).resolve()
    try:
        load_file(path)  # read now: a missing or malformed file fails before any flight
    except MissionError as exc:
        raise ScenarioError(f"{where}: {exc}") from None
    return str(path)


def _step(raw: Any, index: int, base: Path) -> Step:
    where = f"step[{index}]"
    table = _table(raw, where)
    _unknown(table, {"name", "at_s", "expect", *ACTIONS}, where)
    if "at_s" not in table:
        raise ScenarioError(f"{where}.at_s: required")
    actions = tuple(
        (key, _action(key, table[key], f"{where}.{key}", base)) for key in ACTIONS if key in table
    )
    raw_expects = table.get("expect", [])
    if not isinstance(raw_expects, list):
        raise ScenarioError(f"{where}.expect: want an array of tables ([[step.expect]])")
    expects = tuple(_expect(e, f"{where}.expect[{i}]") for i, e in enumerate(raw_expects))
    if not actions and not expects:
        raise ScenarioError(f"{where}: a step needs an action or an expect")
    return Step(
        name=str(table.get("name", f"step {index}")),
        at_s=_number(table["at_s"], f"{where}.at_s", minimum=0.0),
        actions=actions,
        expects=expects,
    )


def parse(data: dict[str, Any], path: Path) -> Scenario:
    """Validate a decoded TOML document (errors name the key path, e.g. ``step[2].at_s``)."""
    _unknown(data, {"scenario", "step"}, "(top level)")
    head = _table(data.get("scenario"), "scenario")
    _unknown(head, {"name", "description", "sitl_args"}, "scenario")
    if not isinstance(head.get("name"), str) or not head["name"]:
        raise ScenarioError("scenario.name: required (a non-empty string)")
    args = head.get("sitl_args", [])
    if not isinstance(args, list) or not all(isinstance(a, str) for a in args):
        raise ScenarioError("scenario.sitl_args: want an array of strings")
    raw_steps = data.get("step")
    if not isinstance(raw_steps, list) or not raw_steps:
        raise ScenarioError("step: want at least one [[step]] table")
    steps = tuple(_step(s, i, path.parent) for i, s in enumerate(raw_steps))
    for i in range(1, len(steps)):
        prev, step = steps[i - 1], steps[i]
        busy = prev.at_s + max((e.within_s + e.hold_s for e in prev.expects), default=0.0)
        if step.at_s < busy:
            raise ScenarioError(
                f"step[{i}].at_s: {step.at_s:g} s is before step[{i - 1}] ends "
                f"(at_s + within_s + hold_s = {busy:g} s)"
            )
    return Scenario(
        name=head["name"], description=str(head.get("description", "")),
        sitl_args=tuple(args), steps=steps, path=path,
    )  # fmt: skip


def load(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    Raises:
        ScenarioError: unreadable file, TOML syntax error, or a schema violation.
    """
    file = Path(path)
    try:
        data = tomllib.loads(file.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ScenarioError(f"{file}: {exc.strerror or exc}") from exc
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ScenarioError(f"{file}: {exc}") from exc
    try:
        return parse(data, file)
    except ScenarioError as exc:
        raise ScenarioError(f"{file}: {exc}") from exc
