"""The results' columns: one row per run, the same columns for every run of a campaign.

==============================  =======  ===================================================
column                          type     meaning
==============================  =======  ===================================================
``run``                         int64    run index, 0-based
``seed``                        int64    the run's ocean and sensor seed
``passed``                      bool     every check passed, no action failed, no error
``GROUP.KEY``                   float64  each dispersion's value (file order, its unit)
``check.K.passed``              bool     the scenario's K-th check (1-based, file order)
``check.K.value``               float64  its field where it was decided (string fields: str)
``check.K.t_s``                 float64  when (s since the scenario started)
``failed_actions``              string   actions the vehicle refused, "; "-separated
``vehicle_warnings``            string   what the vehicle said at WARNING or worse, each
                                         text once at its first time: "t=100.00 s Leak
                                         Detected; ..." (a failsafe, a fence breach)
``step.J.CHANNEL.METRIC``       float64  step J's response (``ground.campaign.metrics``)
``nav.error_max_m`` (..rms, ..final)  float64  horizontal navigation error (with sensors)
``wall_s``                      float64  wall time of the run (s): not deterministic
``worker``                      string   host:pid that ran it: not deterministic
``error``, ``traceback``        string   why the run could not be flown ("" if it was)
==============================  =======  ===================================================

Everything but ``wall_s`` and ``worker`` is a pure function of the campaign file and the
run index (:data:`NONDETERMINISTIC`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ground.campaign.host import NavError
from ground.campaign.metrics import metric_columns
from ground.campaign.plan import RunDraw
from ground.campaign.spec import Campaign
from ground.runner import Report, Result
from ground.telemetry import Telemetry
from ground.texts import WARNING, VehicleText

#: Columns that are not a function of the campaign and the run index.
NONDETERMINISTIC = ("wall_s", "worker")
#: Telemetry fields whose check values are text (``mode``, ``mission_state``...), from the
#: ``Telemetry`` dataclass's own annotations.
TEXT_FIELDS = frozenset(f.name for f in dataclasses.fields(Telemetry)
                        if f.type in ("str", "str | None", str))  # fmt: skip
NAV_COLUMNS = ("nav.error_max_m", "nav.error_rms_m", "nav.error_final_m")


@dataclass(frozen=True, slots=True, kw_only=True)
class CheckInfo:
    """One check of the scenario as the results name it."""

    key: str  # "check.K"
    step: str
    name: str
    field: str
    want: str


def checks_of(campaign: Campaign) -> list[CheckInfo]:
    """The scenario's checks in file order."""
    out: list[CheckInfo] = []
    for step in campaign.scenario.steps:
        for e in step.expects:
            out.append(CheckInfo(key=f"check.{len(out) + 1}", step=step.name, name=e.name,
                                 field=e.field, want=e.describe()))  # fmt: skip
    return out


def schema_of(campaign: Campaign) -> list[tuple[str, str]]:
    """Every column with its type name (``int64``, ``float64``, ``bool``, ``string``)."""
    cols = [("run", "int64"), ("seed", "int64"), ("passed", "bool")]
    cols += [(d.name, "float64") for d in campaign.dispersions]
    for c in checks_of(campaign):
        value_type = "string" if c.field in TEXT_FIELDS else "float64"
        cols += [(f"{c.key}.passed", "bool"), (f"{c.key}.value", value_type),
                 (f"{c.key}.t_s", "float64")]  # fmt: skip
    cols += [("failed_actions", "string"), ("vehicle_warnings", "string")]
    cols += [(name, "float64") for name in metric_columns(campaign.scenario)]
    if campaign.has_sensors:
        cols += [(name, "float64") for name in NAV_COLUMNS]
    cols += [("wall_s", "float64"), ("worker", "string"), ("error", "string"),
             ("traceback", "string")]  # fmt: skip
    return cols


def _value(value: Any, field: str) -> Any:
    if field in TEXT_FIELDS:
        return None if value is None else str(value)
    if value is None:
        return math.nan
    return float(value)


def _checks(campaign: Campaign, results: tuple[Result, ...]) -> tuple[dict[str, Any], list[str]]:
    """The check columns, and the failed results that are not checks (refused actions)."""
    out: dict[str, Any] = {}
    others: list[str] = []
    at = 0
    for c in checks_of(campaign):
        found = None
        while at < len(results) and found is None:
            r = results[at]
            at += 1
            if (r.step, r.what) == (c.step, c.name):
                found = r
            elif not r.passed:
                others.append(f"{r.step}: {r.what}: {r.detail}")
        out[f"{c.key}.passed"] = bool(found is not None and found.passed)
        out[f"{c.key}.value"] = _value(found.value if found else None, c.field)
        out[f"{c.key}.t_s"] = math.nan if found is None or found.t_s is None else found.t_s
    others += [f"{r.step}: {r.what}: {r.detail}" for r in results[at:] if not r.passed]
    return out, others


def warnings_text(texts: tuple[VehicleText, ...]) -> str:
    """The ``vehicle_warnings`` of a run: each WARNING-or-worse text once, at its first time."""
    seen: dict[str, float] = {}
    for said in texts:
        if said.severity <= WARNING and said.text not in seen:
            seen[said.text] = said.t_s
    return "; ".join(f"t={t:.2f} s {text}" for text, t in seen.items())


def failure_reason(row: Mapping[str, Any]) -> str:
    """Why a failed run failed, in one line (the progress lines, the report).

    Its error if it could not be flown; else the actions the vehicle refused and the checks
    that failed; then what the vehicle warned of (``vehicle_warnings``; absent from results
    written before that column).
    """
    why = str(row.get("error") or "")
    if not why:
        failed = [k.split(".")[1] for k, v in row.items()
                  if k.startswith("check.") and k.endswith(".passed") and v is False]  # fmt: skip
        parts = [str(row.get("failed_actions") or "")]
        parts.append(f"check {', '.join(failed)} failed" if failed else "")
        why = "; ".join(p for p in parts if p) or "a check failed"
    said = row.get("vehicle_warnings")
    return why + (f"; the vehicle said: {said}" if said else "")


def row_of(
    campaign: Campaign, run: RunDraw, *, report: Report | None,
    metrics: Mapping[str, float] | None, nav: NavError | None, error: str, trace: str,
    wall_s: float, worker: str,
) -> dict[str, Any]:  # fmt: skip
    """The row of one run (``report`` None: the run could not be flown, see ``error``)."""
    row: dict[str, Any] = {"run": run.index, "seed": run.seed}
    row.update(run.values)
    checks, others = _checks(campaign, report.results if report is not None else ())
    row.update(checks)
    row["failed_actions"] = "; ".join(others)
    row["vehicle_warnings"] = warnings_text(report.texts if report is not None else ())
    names = metric_columns(campaign.scenario)
    row.update({n: (metrics or {}).get(n, math.nan) for n in names})
    if campaign.has_sensors:
        values = (nav.max_m, nav.rms_m, nav.final_m) if nav else (math.nan,) * 3
        row.update(zip(NAV_COLUMNS, values, strict=True))
    passed = not error and not others and all(v for k, v in checks.items()
                                               if k.endswith(".passed"))  # fmt: skip
    row.update(passed=bool(passed), wall_s=wall_s, worker=worker, error=error, traceback=trace)
    return {name: row[name] for name, _ in schema_of(campaign)}
