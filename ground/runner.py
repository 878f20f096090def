"""Run a :class:`ground.scenario.Scenario` against a Vehicle: progress lines and a summary.

Scenario time 0 is the vehicle's simulated time when the run starts. Each step waits (in
simulated time) until its ``at_s``, issues its actions (each must be confirmed, or is shown
as sent but unconfirmed by a vehicle that does not echo setpoints) and then decides its checks
together, each on every telemetry sample from when the actions went out and by its own
deadline, however long the others take (``Vehicle.wait_all``). A failed action or
check is recorded and the run goes on; a lost link ends it (the remaining checks count as
failed). What the vehicle says (STATUSTEXT) during the run is among the lines, at the time
it was heard ("says Mission: 3 WP", "says WARNING: Fence breached").

With the vehicle in lock-step (``Vehicle.pause``, what ``remus-ground run --spawn`` does) the
vehicle stands exactly at ``at_s`` while the actions go out, and no wait runs it past the
next step's ``at_s``, so the same file gives the same lines and the same table on any machine.
"""

from __future__ import annotations

import contextlib
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TextIO

from ground.commands import Confirmation
from ground.errors import GroundError, LinkLostError
from ground.scenario import Goto, Scenario, Step
from ground.telemetry import Telemetry
from ground.texts import WARNING, VehicleText
from ground.vehicle import Vehicle
from ground.waits import Samples, Wait

#: With ``progress``, the wait for a step's start goes in pieces of this much simulated time
#: (s), so that a long one (a typo in ``at_s``, a mission of hours) can say how far it is.
SLEEP_PIECE_S = 300.0
#: Wall seconds between two progress lines.
PROGRESS_EVERY_S = 10.0


@dataclass(frozen=True, slots=True, kw_only=True)
class Result:
    """One line of the summary: an action or a check, whether it passed, and the detail.

    For a check, ``value`` is its field's value where it was decided (when it passed, or the
    last sample when it failed) and ``t_s`` that time (scenario seconds); None for actions.
    """

    step: str
    what: str
    passed: bool
    detail: str
    value: float | bool | str | None = None
    t_s: float | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class Report:
    """All results of a run."""

    scenario: str
    results: tuple[Result, ...]
    #: What the vehicle said during the run, as printed (times: scenario s).
    texts: tuple[VehicleText, ...] = ()

    @property
    def passed(self) -> bool:
        """True when every action and check passed."""
        return all(r.passed for r in self.results)


def _apply(vehicle: Vehicle, key: str, value: Any) -> tuple[str, Confirmation | None]:
    """Issue one action; return its description and how it was confirmed."""
    setters: dict[str, tuple[Callable[[Any], object], str]] = {
        "mode": (vehicle.set_mode, "mode {}"),
        "rpm": (vehicle.set_rpm, "rpm {:g}"),
        "speed_m_s": (vehicle.set_speed, "speed {:g} m/s"),
        "depth_m": (vehicle.set_depth, "depth {:g} m"),
        "pitch_deg": (vehicle.set_pitch, "pitch {:g} deg"),
        "heading_deg": (vehicle.set_heading, "heading {:g} deg"),
        "yaw_rate_deg_s": (vehicle.set_yaw_rate, "yaw rate {:g} deg/s"),
        "mission_upload": (vehicle.upload_mission, "mission upload {}"),
    }
    if key == "params":
        return _set_params(vehicle, value), None
    if key == "arm":
        return ("arm" if value else "disarm"), (vehicle.arm if value else vehicle.disarm)()
    if key == "mission_start":
        return "mission start", vehicle.start_mission() if value else None
    if key == "goto":
        return value.describe(), fly_to(vehicle, value)
    setter, text = setters[key]
    done = setter(value)
    return text.format(value), done if isinstance(done, Confirmation) else None


def _action_text(key: str, value: Any) -> str:
    """How an action reads in a result that failed."""
    if key == "params":
        return "params " + ", ".join(f"{name} = {v:g}" for name, v in value)
    return f"{key} = {value}"


def _set_params(vehicle: Vehicle, params: tuple[tuple[str, float], ...]) -> str:
    """Set each parameter (confirmed by its echo); GroundError names every one refused."""
    refused = []
    for name, value in params:
        try:
            vehicle.set_param(name, value)
        except GroundError as exc:
            refused.append(f"{name}: {exc}")
    if refused:
        raise GroundError("; ".join(refused))
    return _action_text("params", params)


def fly_to(vehicle: Vehicle, goto: Goto) -> Confirmation:
    """Send a goto (a scenario step's, or the CLI's): at lat/lon or north/east of home."""
    go = vehicle.goto_offset if goto.of_home else vehicle.goto
    return go(*goto.point, goto.depth_m, speed_m_s=goto.speed_m_s, radius_m=goto.radius_m)


class Runner:
    """Runs one scenario, printing its lines to ``out``.

    ``progress`` (the CLI's stderr) also hears, every ``progress_every_s`` wall seconds, how
    far a long wait for a step's start has come. Those lines depend on the machine's speed,
    so they never go to ``out``; the vehicle stops at the same simulated instants either way.
    """

    def __init__(
        self, vehicle: Vehicle, scenario: Scenario, *, out: TextIO,
        progress: TextIO | None = None, progress_every_s: float = PROGRESS_EVERY_S,
    ) -> None:  # fmt: skip
        self.vehicle, self.scenario, self.out = vehicle, scenario, out
        self.progress, self.progress_every_s = progress, progress_every_s
        self.t0 = 0.0
        self.results: list[Result] = []
        self._heard = 0  # the vehicle's texts read so far (``_vehicle_said``)
        self._said: list[VehicleText] = []  # and printed, for the report

    def _now(self) -> float:
        return self.vehicle.time_boot_s - self.t0

    def _say(self, text: str, *, at: float | None = None) -> None:
        """One line at scenario time ``at`` (default: now), after the texts said before it."""
        at = self._now() if at is None else at
        self._vehicle_said(before=at)
        print(f"[t={at:7.2f} s] {text}", file=self.out, flush=True)

    def _vehicle_said(self, *, before: float | None = None, final: bool = False) -> None:
        """The vehicle's texts from before now, at their times ("says"; warnings named).

        In lock-step that is the same lines on any machine: a text heard before the program's
        position came before the chunk the program stands in, and that chunk's end is in (a
        text of this very instant, a command's answer perhaps, may still be on its way: it
        waits for the next line). ``final``: the run is over; after a round trip to the
        vehicle (its answer comes after all it said before) the texts of now as well.
        """
        if final:
            with contextlib.suppress(GroundError):
                self.vehicle.sim_time_s()
        now = (self._now() if before is None else before) + (1e-9 if final else -1e-9)
        for said in self.vehicle.texts(self._heard):
            t = said.t_s - self.t0
            if t > now:
                break
            level = f"{said.level}: " if said.severity <= WARNING else ""
            print(f"[t={t:7.2f} s]   says {level}{said.text}", file=self.out, flush=True)
            self._said.append(said)
            self._heard += 1

    def _record(
        self, step: Step, what: str, *, passed: bool, detail: str, at: Telemetry | None = None,
        field: str = "",
    ) -> None:  # fmt: skip
        result = self._result(step, what, passed=passed, detail=detail, at=at, field=field)
        self.results.append(result)
        self._say(_verdict(result))

    def _result(
        self, step: Step, what: str, *, passed: bool, detail: str, at: Telemetry | None,
        field: str,
    ) -> Result:  # fmt: skip
        value = getattr(at, field, None) if at is not None else None
        t_s = at.time_boot_s - self.t0 if at is not None else None
        return Result(step=step.name, what=what, passed=passed, detail=detail, value=value,
                      t_s=t_s)  # fmt: skip

    def run(self) -> Report:
        """Run every step; return the report (never raises GroundError)."""
        # Scenario time 0 is the vehicle's now: a vehicle just connected to (its HEARTBEAT
        # came first) may not have said its time yet (``Vehicle.now_s`` reads on to it).
        self.t0 = self.vehicle.now_s()
        self._heard = self.vehicle.text_count  # what it said before the scenario is not its
        self._say(f"scenario {self.scenario.name!r}: {len(self.scenario.steps)} steps")
        for index, step in enumerate(self.scenario.steps):
            try:
                self._step(step)
            except LinkLostError as exc:
                self._record(step, "link", passed=False, detail=str(exc))
                for rest in self.scenario.steps[index + 1 :]:
                    for expect in rest.expects:
                        self._record(rest, expect.name, passed=False, detail="not run")
                break
        self._vehicle_said(final=True)
        texts = tuple(VehicleText(t.t_s - self.t0, t.severity, t.text) for t in self._said)
        return Report(scenario=self.scenario.name, results=tuple(self.results), texts=texts)

    def _sleep_until(self, step: Step) -> None:
        """Let simulated time pass to the step's ``at_s`` (with ``progress``: in pieces)."""
        end = self.t0 + step.at_s
        if self.progress is None:
            self.vehicle.sleep_until(end)
            return
        said = time.monotonic()
        while True:
            until = min(end, self.vehicle.time_boot_s + SLEEP_PIECE_S)
            self.vehicle.sleep_until(until)
            if until >= end:
                return
            if time.monotonic() - said >= self.progress_every_s:
                said = time.monotonic()
                print(f"remus-ground: {self.scenario.name}: t={self._now():.0f} s of "
                      f"{step.at_s:g} s before {step.name!r}", file=self.progress,
                      flush=True)  # fmt: skip

    def _step(self, step: Step) -> None:
        if step.at_s > self._now():
            self._sleep_until(step)
        self._say(f"{step.name} (at_s={step.at_s:g})")
        start = self._now()  # checks count from when the actions went out
        with self.vehicle.samples() as samples:  # free-running: the samples from now on
            for key, value in step.actions:
                self._act(step, key, value)
            self._checks(step, start, samples)

    def _act(self, step: Step, key: str, value: Any) -> None:
        try:
            what, done = _apply(self.vehicle, key, value)
        except LinkLostError:
            raise
        except (GroundError, ValueError, NotImplementedError) as exc:
            self._record(step, _action_text(key, value), passed=False, detail=str(exc))
        else:
            if done is None or done.confirmed:
                self._say(f"  ok   {what}")
            else:
                self._say(f"  sent {what} (unconfirmed: {done.by})")

    def _checks(self, step: Step, start: float, samples: Samples) -> None:
        """The step's checks, decided together, each by its own deadline from ``start``.

        Each is decided on every sample from when the actions went out (``samples``, opened
        then: free-running, the actions take time), however long the others take; the
        results keep the file's order, the lines say each verdict at the time it was decided.
        """
        if not step.expects:
            return
        waits = []
        for expect in step.expects:
            deadline = start + expect.within_s
            self._say(f"  wait {expect.name} (by t={deadline:g} s)")
            waits.append(Wait(timeout_s=expect.within_s, hold_s=expect.hold_s,
                              fields={expect.field: expect.condition}))  # fmt: skip
        decided = self.vehicle.wait_all(waits, samples=samples)
        results = []
        for expect, d in zip(step.expects, decided, strict=True):
            detail = str(d.error)
            if d.passed:
                value = getattr(d.tel, expect.field)
                shown = f"{value:.3f}" if isinstance(value, float) else str(value)
                detail = f"{shown} at t={d.tel.time_boot_s - self.t0:.2f} s"
            results.append(self._result(step, expect.name, passed=d.passed,
                                        detail=detail, at=d.tel, field=expect.field))  # fmt: skip
        self.results += results  # in the file's order (the table, a campaign's columns)
        for i in sorted(range(len(decided)), key=lambda i: decided[i].at_s):
            self._say(_verdict(results[i]), at=decided[i].at_s - self.t0)


def _verdict(result: Result) -> str:
    """A result's progress line."""
    detail = f": {result.detail}" if result.detail else ""
    return f"  {'PASS' if result.passed else 'FAIL'} {result.what}{detail}"


def summary_table(report: Report) -> str:
    """A plain-text table of every result and a closing verdict line."""
    rows = [("#", "step", "check", "result", "detail")]
    rows += [
        (str(i + 1), r.step, r.what, "PASS" if r.passed else "FAIL", r.detail)
        for i, r in enumerate(report.results)
    ]
    widths = [max(len(row[c]) for row in rows) for c in range(4)]
    lines = ["  ".join(cell.ljust(widths[c]) for c, cell in enumerate(row[:4])) + "  " + row[4]
             for row in rows]  # fmt: skip
    lines.insert(1, "-" * min(len(lines[0]) + 20, 120))
    failed = sum(not r.passed for r in report.results)
    verdict = (
        f"{report.scenario}: all {len(report.results)} passed"
        if failed == 0
        else f"{report.scenario}: {failed} of {len(report.results)} FAILED"
    )
    return "\n".join([*lines, "", verdict])


def junit_xml(report: Report) -> str:
    """The report as JUnit XML, the test report CI systems read (GitLab, Jenkins, GitHub).

    One test suite (the scenario), one test case per action and check, in order: classname
    ``<scenario>.<step>``, name the check; a failed one has a ``failure`` with its detail,
    a passed one its detail as output. Times are simulated (scenario s, in the detail). What
    the vehicle said is the suite's output, a line a text.
    """
    counts = {"tests": str(len(report.results)),
              "failures": str(sum(not r.passed for r in report.results))}  # fmt: skip
    suites = ET.Element("testsuites", counts)
    suite = ET.SubElement(suites, "testsuite", {"name": report.scenario, **counts, "errors": "0"})
    for r in report.results:
        case = ET.SubElement(suite, "testcase", classname=f"{report.scenario}.{r.step}",
                             name=r.what)  # fmt: skip
        if r.passed:
            ET.SubElement(case, "system-out").text = r.detail
        else:
            ET.SubElement(case, "failure", message=r.detail, type="check failed").text = r.detail
    if report.texts:
        ET.SubElement(suite, "system-out").text = "\n".join(
            f"[t={t.t_s:7.2f} s] {t.level}: {t.text}" for t in report.texts)  # fmt: skip
    ET.indent(suites)
    return ET.tostring(suites, encoding="unicode", xml_declaration=True) + "\n"
