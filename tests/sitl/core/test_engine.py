"""sitl/core/engine.py: the reboot restarts the vehicle's computer, not the ocean, headless;
blocks of steady steps give what single steps give."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
import pytest

from autopilot.guidance import Point
from autopilot.mission_executor import Surface, Waypoint
from autopilot.state import I_N, I_Q, I_THETA, I_U, I_X, I_Z
from sitl.core import GotoTarget, ManualInput, Mode, Simulation, TurnRequest, simulation
from sitl.core import engine as engine_module
from sitl.recording.rows import StepRows

DEPTH_TOL_M = 0.05


def test_reboot_restarts_the_computer_not_the_ocean():
    sim = simulation()
    sim.arm()
    sim.set_mode("GUIDED")
    sim.set_rpm(2000)
    sim.set_depth(5.0)
    sim.step(2000)
    before = sim.state
    used = sim.energy.state.used_ah
    k = sim.k
    sim.reboot()
    assert (sim.mode, sim.armed) == (Mode.MANUAL, False)
    assert sim.k == k, "the clock runs on"
    assert sim.state[I_X] == before[I_X], "the vehicle stays where it is"
    assert sim.state[I_Z] == pytest.approx(before[I_Z], abs=DEPTH_TOL_M)
    assert sim.energy.state.used_ah == used, "the battery is not recharged"
    assert sim.state[I_N] == before[I_N]
    sim.step(300)
    assert sim.command.n == 0.0


# ---------------------------------------------------------------- steady steps == single steps
#: Step functions: one call per step, ``step(n)``, and ``step_until_event`` as the MAVLink
#: vehicle calls it (the events of a block end it).
def _one_by_one(sim: Simulation, n: int) -> list[Any]:
    return [e for _ in range(n) for e in sim.step(1)]


def _until_event(sim: Simulation, n: int) -> list[Any]:
    events: list[Any] = []
    end = sim.k + n
    while sim.k < end:
        events += sim.step_until_event(end - sim.k)
    return events


STEPPERS: dict[str, Callable[[Simulation, int], list[Any]]] = {
    "step(n)": lambda sim, n: sim.step(n),
    "step_until_event": _until_event,
}


class _Rows:
    """A recorder that takes the engine's rows (``step_rows``) and keeps every block drained."""

    def __init__(self, cap: int) -> None:
        self.blocks: list[tuple[Any, ...]] = []
        #: Everything else the engine sent, in order: events, navigation, drawings.
        self.sends: list[tuple[str, Any, Any]] = []
        self.rows = StepRows(lambda: self.blocks.append(self.rows.take()))
        self.rows.cap, self.rows.due_ns = cap, 2**62

    def step_rows(self) -> StepRows:
        return self.rows

    def kept(self) -> list[tuple[Any, ...]]:
        """Every block without its wall clocks: rows, times, values, command and changes."""
        self.blocks.append(self.rows.take())
        return [(n, t, v.tobytes(), cmds, changes) for n, t, _, v, cmds, changes in self.blocks]

    def record_packed(self, *a: Any) -> None:
        raise AssertionError("want the engine to write its rows itself")

    def event(self, *a: Any, **kw: Any) -> None:
        self.sends.append(("event", a, kw))

    def mission(self, *a: Any, **kw: Any) -> None:
        self.sends.append(("mission", repr(a), repr(kw)))

    def fence(self, *a: Any, **kw: Any) -> None:
        self.sends.append(("fence", repr(a), repr(kw)))

    def environment(self, *a: Any, **kw: Any) -> None:
        self.sends.append(("environment", repr(a), repr(kw)))

    def navigation(self, *a: Any, **kw: Any) -> None:
        self.sends.append(("navigation", a, kw))

    def close(self) -> None: ...


def _flight(
    step: Callable[[Simulation, int], list[Any]], rows: _Rows | None, water: str | None
) -> list[Any]:
    """A flight through what steady steps must leave alone; its trace after each leg."""
    sim = simulation(recorder=rows, environment=water, seed=7)  # type: ignore[arg-type]
    trace: list[Any] = []

    def leg(n: int) -> None:
        events = [repr(e) for e in step(sim, n)]
        trace.append((sim.k, sim.s.tobytes(), sim._st.tobytes(), events, sim.mode, sim.armed,
                      sim.energy.state, sim.energy.watch))  # fmt: skip

    leg(37)  # disarmed
    sim.arm()
    sim.set_mode("GUIDED")
    sim.set_rpm(1500)
    sim.set_depth(5.0)
    sim.set_heading(math.radians(90))
    leg(1234)
    sim.set_depth(2.0)
    leg(333)
    sim.turn(TurnRequest(heading=math.radians(200), rate=math.radians(8), direction=1))
    leg(1801)  # the turn's rate, then its hand-over to the heading (15 s in)
    sim.goto(GotoTarget(position=Point(north=40.0, east=25.0), depth=3.0))  # 10 Hz guidance
    leg(1501)
    sim.set_mode("ALT_HOLD")
    sim.manual(ManualInput(forward=0.5, vertical=0.8, yaw=0.0))  # the stick moves the depth target
    leg(251)
    sim.set_mission((Waypoint(position=Point(north=30.0, east=-20.0), depth=2.0), Surface()))
    assert sim.start_mission().ok
    leg(1111)
    sim.config = replace(sim.config, autopilot_divisor=3)  # the autopilot every third step
    assert sim.set_mode("GUIDED").ok
    leg(777)
    sim.set_rpm(2500)
    sim.set_depth(30.0)  # in the ocean: the 25 m seafloor, its contact and the abort
    leg(7500)
    sim.disarm()
    leg(55)
    leg(2345)  # disarmed: the plant alone, rising to the surface on its buoyancy
    sim.set_mode("ALT_HOLD")
    sim.manual(ManualInput(forward=0.0, vertical=-0.8, yaw=0.0))  # a stick, disarmed
    leg(123)
    return trace


def _count_steady(monkeypatch: pytest.MonkeyPatch, *, ocean: bool = False) -> list[tuple[int, int]]:
    """(steps asked, steps run) of every ``steady_steps`` (``steady_ocean_steps``) call."""
    calls: list[tuple[int, int]] = []
    name, m_at = ("steady_ocean_steps", 9) if ocean else ("steady_steps", 11)
    real = getattr(engine_module, name)

    def counted(*args: Any) -> int:
        ran: int = real(*args)
        calls.append((args[m_at], ran))
        return ran

    monkeypatch.setattr(engine_module, name, counted)
    return calls


#: Still water, and an ocean: currents, sensors, navigation, a 25 m seafloor.
WATERS = {"still": None, "ocean": "coastal_survey"}


@pytest.mark.parametrize("water", list(WATERS))
@pytest.mark.parametrize("recorded", [False, True], ids=["no recorder", "rows"])
@pytest.mark.parametrize("stepper", list(STEPPERS))
def test_steady_steps_equal_single_steps(
    monkeypatch: pytest.MonkeyPatch, stepper: str, recorded: bool, water: str
) -> None:
    """Blocks of steps give every step's state, controller state, event and row, bit for bit."""
    single_rows, block_rows = (_Rows(97), _Rows(97)) if recorded else (None, None)
    want = _flight(_one_by_one, single_rows, WATERS[water])
    calls = _count_steady(monkeypatch, ocean=WATERS[water] is not None)
    got = _flight(STEPPERS[stepper], block_rows, WATERS[water])
    for i, (w, g) in enumerate(zip(want, got, strict=True)):
        assert g[0] == w[0], f"leg {i}: want k={w[0]} got k={g[0]}"
        assert g[1:6] == w[1:6], (
            f"leg {i}: the state, controller state or events differ at k={g[0]}"
        )
        assert g[6:] == w[6:], f"leg {i}: want the battery {w[6:]} got {g[6:]} at k={g[0]}"
    if single_rows is not None and block_rows is not None:
        assert block_rows.kept() == single_rows.kept(), "want the same rows, times and changes"
        assert block_rows.sends == single_rows.sends, "want the same events and navigation"
        if WATERS[water] is not None:
            navs = sum(1 for c in single_rows.sends if c[0] == "navigation")
            assert navs > 1000, f"want the navigation rows compared got {navs}"
    steady = sum(ran for _, ran in calls)
    assert steady > 0.6 * want[-1][0], f"want most steps steady got {steady} of {want[-1][0]}"
    if WATERS[water] is not None:
        contact = [e for leg in want for e in leg[3] if e.startswith("BottomContact")]
        assert len(contact) == 1, f"want one bottom contact in the ocean got {contact}"


@pytest.mark.parametrize("armed", [True, False], ids=["armed", "disarmed"])
def test_a_fault_inside_steady_steps_is_reported_at_its_step(
    monkeypatch: pytest.MonkeyPatch, armed: bool
) -> None:
    """The plant's pitch guard trips inside a block: the same step and notice as one by one."""
    s0 = np.zeros(15)
    s0[I_THETA], s0[I_Q], s0[I_U] = math.radians(75.0), 3.0, 1.5  # trips at t = 0.09 s
    out = []
    calls: list[tuple[int, int]] = []
    for step in (_one_by_one, STEPPERS["step(n)"]):
        if step is not _one_by_one:
            calls = _count_steady(monkeypatch)
        sim = simulation(initial_state=s0)
        if armed:
            sim.arm()
        sim.set_mode("MANUAL")
        events = step(sim, 300)
        out.append((sim.k, sim.s.tobytes(), [repr(e) for e in events]))
    assert any("guard" in e for e in out[0][2]), f"want the pitch guard to trip got {out[0][2]}"
    assert out[1] == out[0], f"want the fault at the same step: {out[0][2]} got {out[1][2]}"
    assert any(ran < asked for asked, ran in calls), f"want a block cut short got {calls}"


def test_a_disarmed_vehicle_drifts_in_steady_steps(monkeypatch: pytest.MonkeyPatch) -> None:
    """Disarmed, every step runs in blocks (to each 10 Hz instant), no command, st kept."""
    sim = simulation()
    sim.arm()
    sim.set_mode("GUIDED")
    sim.set_rpm(1500)
    sim.set_depth(5.0)
    sim.step(1500)
    sim.disarm()
    st = sim._st.copy()
    calls = _count_steady(monkeypatch)
    sim.step(1000)
    steady = sum(ran for _, ran in calls)
    assert steady >= 990, f"want every disarmed step steady got {steady} of 1000"
    assert sim.command.n == 0.0, f"want no propeller command got {sim.command.n} at t={sim.t}"
    assert sim._st.tobytes() == st.tobytes(), f"want the controller state kept at t={sim.t}"


@pytest.mark.parametrize("stepper", ["one by one", *STEPPERS])
def test_the_10_hz_checks_read_the_state_at_their_instant(
    stepper: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """At t = k * dt, k a multiple of 10, after the step to t: the same with blocks of steps.

    With a check that may act (``ticks_are_quiet`` False): the quiet ones run in the block.
    """
    seen: list[tuple[int, bytes]] = []
    real = engine_module.Engine._slow_checks
    monkeypatch.setattr(engine_module.Engine, "ticks_are_quiet", lambda self, q: False)

    def spy(self: Any) -> None:
        seen.append((self.k, self.s.tobytes()))
        real(self)

    monkeypatch.setattr(engine_module.Engine, "_slow_checks", spy)
    sim = simulation()
    sim.arm()
    sim.set_mode("GUIDED")
    sim.set_rpm(1500)
    sim.set_depth(5.0)
    step = _one_by_one if stepper == "one by one" else STEPPERS[stepper]
    states = {0: sim.s.tobytes()}
    for _ in range(9):  # the state kept where the checks should see it
        step(sim, 10)
        states[sim.k] = sim.s.tobytes()
    step(sim, 5)
    ks = [k for k, _ in seen]
    assert ks == list(range(10, 100, 10)), f"want the checks at k = 10, 20, .., 90 got {ks}"
    for k, s in seen:
        assert s == states[k], f"want the checks to read the state at t={k * sim.dt:.2f}"


# ---------------------------------------------------------------- quiet 10 Hz instants
def _flying(**kw: Any) -> Simulation:
    sim = simulation(**kw)
    sim.arm()
    sim.set_mode("GUIDED")
    sim.set_rpm(1500)
    sim.set_depth(5.0)
    return sim


@pytest.mark.parametrize("water", list(WATERS))
def test_quiet_instants_run_inside_the_block_as_the_checks_would(
    monkeypatch: pytest.MonkeyPatch, water: str
) -> None:
    """No pilot, fence or leak: a block runs through the instants, the battery drawn there.

    In an ocean, in its current (the speed through the water), unrecorded.
    """
    env = {"environment": WATERS[water], "seed": 3}
    want = _flying(**env)
    _one_by_one(want, 3000)
    checks: list[int] = []
    real = engine_module.Engine._slow_checks

    def spy(self: Any) -> None:
        checks.append(self.k)
        real(self)

    calls = _count_steady(monkeypatch, ocean=WATERS[water] is not None)
    monkeypatch.setattr(engine_module.Engine, "_slow_checks", spy)
    got = _flying(**env)
    got.step(3000)
    assert got.energy.state == want.energy.state, (
        f"want the battery {want.energy.state} got {got.energy.state} at t={got.t:.1f}"
    )
    assert got.s.tobytes() == want.s.tobytes(), f"want the same state at t={got.t:.1f}"
    longest = max(ran for _, ran in calls)
    assert longest > 10, f"want blocks through the 10 Hz instants got at most {longest} steps"
    assert len(checks) < 10, (
        f"want the quiet instants run in the blocks got {len(checks)} in Python"
    )
    assert want.energy.state.used_ah > 0.0, "want the battery drawn"


@pytest.mark.parametrize("case", ["low voltage", "low capacity", "empty", "disarmed empty"])
def test_a_battery_failsafe_is_met_at_the_same_instant_in_blocks(case: str) -> None:
    """The instant that crosses a threshold ends the block; the failsafe acts as one by one."""
    out = []
    for step in (_one_by_one, STEPPERS["step(n)"]):
        sim = _flying()
        sim.step(200)
        bf = sim.settings.battery_failsafe
        volts = sim.energy.state.voltage_v
        if case == "low voltage":  # 0.05 V under the pack now: crossed as it sags
            fs = replace(bf, low_volt_v=volts - 0.05, crt_volt_v=0.0, low_timer_s=2.0)
        elif case == "low capacity":
            fs = replace(bf, low_mah=sim.energy.remaining_mah() - 15.0, crt_volt_v=0.0,
                         low_volt_v=0.0)  # fmt: skip
        else:
            fs = replace(bf, low_volt_v=0.0, crt_volt_v=0.0)
        sim.set_settings(replace(sim.settings, battery_failsafe=fs))
        if case.endswith("empty"):
            sim.set_battery_charge(0.0002)
        if case == "disarmed empty":
            sim.disarm()
        events = step(sim, 6000)
        out.append((sim.k, sim.s.tobytes(), [repr(e) for e in events], sim.mode, sim.armed,
                    sim.energy.state, sim.energy.watch))  # fmt: skip
    texts = [e for e in out[0][2] if "Battery" in e]
    assert texts, f"want a battery notice in {case} got {out[0][2]}"
    assert out[1] == out[0], f"want {texts} at the same instants, got {out[1][2]}"


@pytest.mark.parametrize("why", ["pilot heard", "fence on", "velocity hold", "leak reported"])
def test_a_check_that_may_act_ends_blocks_at_the_instants(
    monkeypatch: pytest.MonkeyPatch, why: str
) -> None:
    """A pilot, a fence, a velocity setpoint's timeout or a leak: the checks run in Python."""
    sim = _flying()
    sim.step(100)
    if why == "pilot heard":
        sim.manual(ManualInput(forward=0.0, vertical=0.0, yaw=0.0))
    elif why == "fence on":
        assert sim.enable_fence(True).ok
    elif why == "velocity hold":
        sim.velocity_hold = (sim.t + 1000.0, 0.0)
    else:
        sim.leak.report(sim.t)
    sim.step(10)
    calls = _count_steady(monkeypatch)
    sim.step(500)
    longest = max((ran for _, ran in calls), default=0)
    assert 0 < longest <= 10, f"want blocks to the 10 Hz instants ({why}) got {longest} steps"


@pytest.mark.parametrize("recorded", [False, True])
def test_kept_steps_are_the_single_steps_states_and_ticks(recorded: bool) -> None:
    """``step_kept``: each kept row is that step's state and controller state, one by one;
    the tick log gives each tick's step and the pack it left, as ``Energy.tick`` leaves it.

    Armed through the 10 Hz instants (the pack drawn), then disarmed (no command); with and
    without a recording (its block copied into the kept rows).
    """
    from autopilot.layout import pack_state
    from autopilot.state import N_STATE
    from sitl.core import KeptSteps
    from sitl.vehicle.energy import L_K, L_USED_AH, L_USED_WH, L_VOLTS, LOG_WIDTH, Q_LOG

    rows = _Rows(37) if recorded else None  # drained every 37 rows: blocks end there too
    want, got = _flying(), _flying(recorder=rows)
    keep = KeptSteps()
    kept_steps = logged = 0
    for leg_end, act in ((1500, None), (1600, "disarm"), (1900, None)):
        for sim in (want, got):
            if act == "disarm":
                sim.disarm()
        while got.k < leg_end:
            k0 = got.k
            events = got.step_kept(leg_end - k0, keep)
            if events is None:
                got.step()
                want.step()
                continue
            kept_steps += keep.n
            logged += keep.ticks
            assert (keep.k0, keep.n) == (k0, got.k - k0), (
                f"want rows of steps {k0 + 1}..{got.k} got k0={keep.k0} n={keep.n}"
            )
            ticks = {int(keep.q[Q_LOG + i * LOG_WIDTH + L_K]): i for i in range(keep.ticks)}
            for j in range(keep.n):
                want.step()
                row = keep.data[j]
                assert row[:N_STATE].tobytes() == want.s.tobytes(), (
                    f"want the state of step {want.k} in row {j} at t={want.t:.2f}"
                )
                if want.armed:
                    st = pack_state(want._ap_state) if want._ap_state is not None else want._st
                    assert row[N_STATE:].tobytes() == np.asarray(st).tobytes(), (
                        f"want the controller state of step {want.k} at t={want.t:.2f}"
                    )
                if want.k in ticks:
                    r = Q_LOG + ticks.pop(want.k) * LOG_WIDTH
                    b = want.energy.state
                    pack = (keep.q[r + L_USED_AH], keep.q[r + L_USED_WH], keep.q[r + L_VOLTS])
                    assert pack == (b.used_ah, b.used_wh, b.voltage_v), (
                        f"want the pack {b} after the tick at t={want.t:.2f} got {pack}"
                    )
            assert not ticks, f"want every logged tick at a kept step got {sorted(ticks)} left"
            assert keep.armed == want.armed
    assert kept_steps > 1700, f"want most steps in kept blocks got {kept_steps} of 1900"
    assert logged > 100, f"want the ticks run in the blocks logged got {logged}"
    assert got.s.tobytes() == want.s.tobytes(), "want the same state at the end"
    assert got.energy.state == want.energy.state, "want the same pack at the end"
    assert want.energy.state.used_ah > 0.0, "want the battery drawn"


def test_no_steps_are_kept_in_an_ocean_or_while_events_wait() -> None:
    from sitl.core import KeptSteps

    keep = KeptSteps()
    ocean = _flying(environment="coastal_survey", seed=1)
    assert (ocean.step_kept(50, keep), ocean.k) == (None, 0), "want nothing run in an ocean"
    still = _flying()
    still.notify("waiting")
    assert (still.step_kept(50, keep), still.k) == (None, 0), "want nothing run: events wait"
