"""Campaign files: what they hold, and errors that name the key path."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import pytest

from ground.campaign.spec import CampaignError, load_campaign
from sitl import dispersions as dist

ROOT = Path(__file__).resolve().parents[3]
DATA = Path(__file__).with_name("data")
SCENARIO = DATA / "short.toml"


def _write(tmp_path: Path, body: str, *, head: str = "runs = 3\nseed = 1\n") -> Path:
    path = tmp_path / "c.toml"
    text = f'[campaign]\nname = "t"\nscenario = "{SCENARIO}"\n{head}\n{textwrap.dedent(body)}'
    path.write_text(text)
    return path


def test_the_shipped_example_is_the_papers_robustness_question() -> None:
    c = load_campaign(ROOT / "campaigns" / "paper-robustness.toml")
    assert (c.runs, c.scenario.name) == (200, "paper")
    laws = {d.name: d.distribution for d in c.dispersions}
    assert laws == {
        "plant.hydro": dist.Uniform(low=0.8, high=1.2),
        "plant.mass": dist.Uniform(low=0.9, high=1.1),
        "environment.current_speed_m_s": dist.Uniform(low=0.0, high=0.3),
        "environment.current_toward_deg": dist.Uniform(low=0.0, high=360.0),
    }
    assert c.files[0] == (ROOT / "campaigns" / "paper-robustness.toml").resolve()


def test_every_kind_of_distribution_and_target_loads(tmp_path: Path) -> None:
    path = _write(tmp_path, """
        [dispersions.plant.X_uu]
        distribution = "normal"
        mean = 1.0
        sd = 0.1
        low = 0.5
        high = 1.5
        [dispersions.gains.NDI_DEP_K1]
        distribution = "choice"
        values = [0.8, 1.0]
        weights = [1, 3]
        [dispersions.gains.heading_k1]
        distribution = "fixed"
        value = 1.2
        [dispersions.initial.depth_m]
        distribution = "grid"
        low = 0.0
        high = 4.0
        count = 3
        [dispersions.sensors.seed]
        distribution = "grid"
        values = [1, 2]
        [dispersions.environment.seafloor_depth_m]
        distribution = "uniform"
        low = 20.0
        high = 30.0
    """, head="seed = 4\n")  # fmt: skip
    c = load_campaign(path)
    assert c.runs == 6, "without runs, a grid gives the count: 3 x 2"
    assert [d.name for d in c.grid] == ["initial.depth_m", "sensors.seed"]
    assert c.grid[0].distribution == dist.Grid(values=(0.0, 2.0, 4.0))


@pytest.mark.parametrize(
    ("body", "head", "message"),
    [
        ("", "runs = 3\n", "campaign.seed: want an integer"),
        ("", "seed = 1\n", "campaign.runs: required (no grid gives it)"),
        ("", "runs = 0\nseed = 1\n", "campaign.runs: want an integer in [1,"),
        ("", "runs = 3\nseed = 1\ncolour = 2\n", "campaign.colour: unknown key"),
        (
            "[dispersions.plant.hydro]\ndistribution = 'uniform'\nlow = 0.8\n",
            None,
            "dispersions.plant.hydro.high: required with distribution = 'uniform'",
        ),
        (
            "[dispersions.plant.hydro]\ndistribution = 'beta'\n",
            None,
            "dispersions.plant.hydro.distribution: want one of fixed, uniform",
        ),
        (
            "[dispersions.plant.hydro]\ndistribution = 'uniform'\nlow = 1.2\nhigh = 0.8\n",
            None,
            "dispersions.plant.hydro.high: want >= low",
        ),
        (
            "[dispersions.plant.hydro]\ndistribution = 'uniform'\nlow = 0.0\nhigh = 1.2\n",
            None,
            "plant.hydro takes (0, 10] x, the distribution gives [0, 1.2]",
        ),
        (
            "[dispersions.plant.hydro]\ndistribution = 'normal'\nmean = 1.0\nsd = 0.1\n",
            None,
            "the distribution gives [-inf, inf]: truncate it",
        ),
        (
            "[dispersions.plant.hydro]\ndistribution = 'fixed'\nvalue = 'x'\n",
            None,
            "dispersions.plant.hydro.value: want a finite number, got 'x'",
        ),
        (
            "[dispersions.plant.hydro]\ndistribution = 'fixed'\nvalue = 1\nlow = 2\n",
            None,
            "dispersions.plant.hydro.low: unknown key",
        ),
        (
            "[dispersions.plant.Q_xx]\ndistribution = 'fixed'\nvalue = 1\n",
            None,
            "dispersions.plant.Q_xx: unknown target 'plant.Q_xx'",
        ),
        (
            "[dispersions.gains.NDI_NOPE]\ndistribution = 'fixed'\nvalue = 1\n",
            None,
            "unknown target 'gains.NDI_NOPE'",
        ),
        (
            "[dispersions.gains.NDI_DEP_K1]\ndistribution = 'fixed'\nvalue = 20\n",
            None,
            "gains.NDI_DEP_K1 takes [0, 10], the distribution gives 20",
        ),
        (
            "[dispersions.weather.wind]\ndistribution = 'fixed'\nvalue = 1\n",
            None,
            "unknown target 'weather.wind'",
        ),
        (
            "[dispersions.sensors.seed]\ndistribution = 'uniform'\nlow = 1\nhigh = 9\n",
            None,
            "sensors.seed is an integer: use fixed, choice or grid",
        ),
        (
            "[dispersions.sensors.seed]\ndistribution = 'choice'\nvalues = [1.5]\n",
            None,
            "sensors.seed takes integers",
        ),
        (
            "[dispersions.plant.hydro]\ndistribution = 'grid'\nvalues = [1.0, 1.1]\n",
            "runs = 3\nseed = 1\n",
            "campaign.runs: 3 is not a multiple of the grid's 2 (2)",
        ),
        (
            "[dispersions.plant.hydro]\ndistribution = 'choice'\nvalues = [1.0]\n"
            "weights = [1, 2]\n",
            None,
            "dispersions.plant.hydro.weights: want 1 weights",
        ),
        (
            "[dispersions.plant.hydro]\ndistribution = 'normal'\nmean = 1\nsd = 0.01\nlow = 2\n"
            "high = 3\n",
            None,
            "keeps 0.0e+00 of the normal: use a uniform",
        ),
        ("[vehicle]\nenvironment = 'nowhere.toml'\n", None, "nowhere.toml"),
        (
            "[vehicle]\nhome = { lat_deg = 95, lon_deg = 0 }\n",
            None,
            "vehicle.home: lat_deg within +-90",
        ),
    ],
)
def test_errors_name_the_key_path(
    tmp_path: Path, body: str, head: str | None, message: str
) -> None:
    path = _write(tmp_path, body, **({"head": head} if head is not None else {}))
    with pytest.raises(CampaignError) as err:
        load_campaign(path)
    text = str(err.value)
    assert text.startswith(str(path)), f"want the file first got {text!r}"
    assert message in text, f"want {message!r} in the error got {text!r}"
    assert "\n" not in text, f"want one line got {text!r}"


def test_a_bad_scenario_and_unreadable_files_are_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[campaign]\nname = 'x'\nscenario = 'missing.toml'\nruns = 1\nseed = 1\n")
    with pytest.raises(CampaignError, match=r"missing\.toml"):
        load_campaign(bad)
    (tmp_path / "syntax.toml").write_text("[campaign\n")
    with pytest.raises(CampaignError, match="not valid TOML"):
        load_campaign(tmp_path / "syntax.toml")
    with pytest.raises(CampaignError, match="No such file"):
        load_campaign(tmp_path / "absent.toml")


def _with_sitl_args(tmp_path: Path, args: str, vehicle: str = "") -> Path:
    scenario = tmp_path / "s.toml"
    scenario.write_text(
        SCENARIO.read_text().replace('name = "short"', f'name = "short"\nsitl_args = {args}')
    )
    camp = tmp_path / "c.toml"
    camp.write_text(f"[campaign]\nname = 't'\nscenario = '{scenario}'\nruns = 1\nseed = 1\n"
                    f"{vehicle}")  # fmt: skip
    return camp


def test_a_scenarios_home_and_environment_are_the_campaigns_unless_it_sets_them(
    tmp_path: Path,
) -> None:
    args = '["--home", "41.524,-70.671,0,90", "--environment=coastal_survey"]'
    base = load_campaign(_with_sitl_args(tmp_path, args)).base
    assert (base.home.lat_deg, base.home.lon_deg) == (41.524, -70.671)
    assert base.home.heading == pytest.approx(math.pi / 2)
    assert base.environment.seafloor is not None, "want the scenario's coastal_survey water"
    own = "[vehicle]\nhome = { lat_deg = 10.0, lon_deg = 20.0 }\n"
    base = load_campaign(_with_sitl_args(tmp_path, args, own)).base
    assert (base.home.lat_deg, base.home.lon_deg) == (10.0, 20.0), "want [vehicle]'s home"


@pytest.mark.parametrize(
    ("args", "why"),
    [('["--seed", "1"]', "'--seed' is not for a campaign"),
     ('["--home", "41.5,-70.6"]', "--home wants LAT,LON,ALT,HEADING"),
     ('["--home"]', "'--home' is not for a campaign")],
)  # fmt: skip
def test_other_scenario_sitl_args_are_refused_with_the_reason(
    tmp_path: Path, args: str, why: str
) -> None:
    with pytest.raises(CampaignError, match=why):
        load_campaign(_with_sitl_args(tmp_path, args))


def test_a_profile_current_cannot_take_a_uniform_speed(tmp_path: Path) -> None:
    path = _write(tmp_path, """
        [vehicle]
        environment = "coastal_survey"
        [dispersions.environment.current_speed_m_s]
        distribution = "fixed"
        value = 0.2
    """)  # fmt: skip
    with pytest.raises(CampaignError, match="current is a depth profile"):
        load_campaign(path)


def test_home_and_files_are_read(tmp_path: Path) -> None:
    env = tmp_path / "env.toml"
    env.write_text("[current]\nspeed_m_s = 0.1\ntoward_deg = 90.0\n")
    path = _write(tmp_path, """
        [vehicle]
        environment = "env.toml"
        home = { lat_deg = 41.5, lon_deg = -70.6, heading_deg = 90.0 }
    """)  # fmt: skip
    c = load_campaign(path)
    assert math.isclose(c.base.home.heading, math.pi / 2)
    assert c.base.environment.current is not None
    assert c.base.environment.current.speed == 0.1
    assert env.resolve() in c.files
    assert not c.has_sensors
