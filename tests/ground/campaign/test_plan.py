"""Run i's values: a pure function of the campaign and i, each dispersion on its own stream."""

from __future__ import annotations

from pathlib import Path

import pytest

from ground.campaign.plan import draw_run, run_seed, run_setup
from ground.campaign.spec import load_campaign

SCENARIO = Path(__file__).with_name("data") / "short.toml"
UNIFORM = "distribution = 'uniform'\nlow = 0.8\nhigh = 1.2\n"


def _campaign(tmp_path: Path, body: str, runs: int = 5, name: str = "c.toml") -> Path:
    path = tmp_path / name
    path.write_text(f"[campaign]\nname = 't'\nscenario = '{SCENARIO}'\nruns = {runs}\n"
                    f"seed = 99\n{body}")  # fmt: skip
    return path


def test_the_same_run_draws_the_same_values_every_time(tmp_path: Path) -> None:
    c = load_campaign(_campaign(tmp_path, f"[dispersions.plant.hydro]\n{UNIFORM}"))
    assert draw_run(c, 3) == draw_run(c, 3)
    values = [draw_run(c, i).as_dict()["plant.hydro"] for i in range(5)]
    assert len(set(values)) == 5, f"want five different draws got {values}"
    assert all(0.8 <= v < 1.2 for v in values)


def test_adding_a_dispersion_changes_no_other_draw(tmp_path: Path) -> None:
    one = load_campaign(_campaign(tmp_path, f"[dispersions.plant.hydro]\n{UNIFORM}", name="a"))
    two = load_campaign(
        _campaign(
            tmp_path,
            f"[dispersions.plant.mass]\n{UNIFORM}[dispersions.plant.hydro]\n{UNIFORM}",
            name="b",
        )
    )
    for i in range(5):
        a, b = draw_run(one, i), draw_run(two, i)
        assert a.as_dict()["plant.hydro"] == b.as_dict()["plant.hydro"], f"run {i}: hydro moved"
        assert a.seed == b.seed, f"run {i}: the run's seed moved"
    assert [k for k, _ in draw_run(two, 0).values] == ["plant.mass", "plant.hydro"]


def test_the_run_seed_is_its_own_stream_and_a_dispersed_seed_replaces_it(tmp_path: Path) -> None:
    c = load_campaign(_campaign(tmp_path, ""))
    assert draw_run(c, 2).seed == run_seed(99, 2) != run_seed(99, 3)
    assert 0 <= run_seed(99, 2) < 2**63
    d = load_campaign(_campaign(tmp_path, "[dispersions.sensors.seed]\ndistribution = 'grid'\n"
                                "values = [7, 8]\n", runs=4))  # fmt: skip
    assert [draw_run(d, i).seed for i in range(4)] == [7, 8, 7, 8]


def test_a_sweep_takes_every_grid_point_and_fresh_draws_on_repeats(tmp_path: Path) -> None:
    body = ("[dispersions.gains.NDI_DEP_K1]\ndistribution = 'grid'\nvalues = [0.5, 1.0]\n"
            "[dispersions.initial.heading_deg]\ndistribution = 'grid'\nvalues = [0, 90, 180]\n"
            f"[dispersions.plant.hydro]\n{UNIFORM}")  # fmt: skip
    c = load_campaign(_campaign(tmp_path, body, runs=12))
    runs = [draw_run(c, i).as_dict() for i in range(12)]
    points = [(r["gains.NDI_DEP_K1"], r["initial.heading_deg"]) for r in runs]
    assert sorted(points[:6]) == [(k, h) for k in (0.5, 1.0) for h in (0.0, 90.0, 180.0)]
    assert points[6:] == points[:6]
    assert runs[0]["plant.hydro"] != runs[6]["plant.hydro"], "a repeat draws afresh"


def test_runs_outside_the_campaign_are_refused(tmp_path: Path) -> None:
    c = load_campaign(_campaign(tmp_path, ""))
    with pytest.raises(IndexError, match=r"runs 0\.\.4"):
        draw_run(c, 5)


def test_the_setup_applies_the_values(tmp_path: Path) -> None:
    body = ("[dispersions.plant.hydro]\ndistribution = 'fixed'\nvalue = 1.1\n"
            "[dispersions.initial.depth_m]\ndistribution = 'fixed'\nvalue = 4.0\n")  # fmt: skip
    c = load_campaign(_campaign(tmp_path, body))
    run = draw_run(c, 0)
    setup = run_setup(c, run)
    assert setup.plant.hydro["X_uu"] == pytest.approx(1.1 * c.base.vehicle.hydro["X_uu"])
    assert setup.inversion is c.base.vehicle, "the autopilot keeps the nominal model"
    assert (setup.initial_depth_m, setup.seed) == (4.0, run.seed)
