"""One run to one row: headless (in process) and against a SITL process, the same row."""

from __future__ import annotations

from pathlib import Path

import pytest

from ground.campaign import execute as ex
from ground.campaign import inprocess
from ground.campaign.bundle import bundle_of
from ground.campaign.spec import load_campaign
from tests.ground.campaign.helpers import row_differences

DATA = Path(__file__).with_name("data")


@pytest.mark.integration
@pytest.mark.parametrize(("name", "run"), [("sensors.toml", 0)])
def test_a_headless_row_equals_the_row_flown_over_udp(name: str, run: int) -> None:
    """With sensors (navigation error from the SITL process); the small campaign's runs
    are compared in test_backends.py."""
    bundle = bundle_of(load_campaign(DATA / name))
    headless = ex.execute(bundle, run)
    over_udp = ex.execute(bundle, run, sitl=True)
    assert headless["error"] == over_udp["error"] == "", over_udp["traceback"]
    diff = row_differences(over_udp, headless)
    assert not diff, f"run {run} of {name}: want the headless row over UDP, differs: {diff}"
    assert headless["check.1.passed"] is True, "the dive passes: the row is not empty"
    if name == "sensors.toml":
        assert headless["nav.error_max_m"] > 0.0, "want a navigation error on sensors"


def test_a_run_that_raises_is_a_row_with_its_traceback(monkeypatch: pytest.MonkeyPatch) -> None:
    def boom(*args: object, **kwargs: object) -> None:
        raise RuntimeError("the plant broke")

    monkeypatch.setattr(ex, "fly_headless", boom)
    row = ex.execute(bundle_of(load_campaign(DATA / "small.toml")), 2)
    assert row["error"] == "RuntimeError: the plant broke"
    assert "Traceback" in row["traceback"]
    assert "boom" in row["traceback"]
    assert (row["run"], row["passed"], row["check.1.passed"]) == (2, False, False)
    assert row["plant.hydro"] == row["plant.hydro"], "the drawn values are still there"


def test_headless_runs_repeat_bit_for_bit() -> None:
    bundle = bundle_of(load_campaign(DATA / "small.toml"))
    first, second = ex.execute(bundle, 0), ex.execute(bundle, 0)
    assert not row_differences(second, first)
    assert first["passed"] is True
    assert first["wall_s"] > 0.0


@pytest.mark.parametrize("name", ["small.toml", "sensors.toml"])
def test_a_headless_row_does_not_depend_on_the_hosts_block_size(
    monkeypatch: pytest.MonkeyPatch, name: str
) -> None:
    """The host runs blocks of steps (as remus-sitl at max speed): the row of single steps."""
    bundle = bundle_of(load_campaign(DATA / name))
    blocks = ex.execute(bundle, 1)
    monkeypatch.setattr(inprocess, "BLOCK_STEPS", 1)
    single = ex.execute(bundle, 1)
    assert inprocess.BLOCK_STEPS == 1
    assert not row_differences(blocks, single), f"{name}: want the rows of single steps"
    assert blocks["passed"] == single["passed"]
