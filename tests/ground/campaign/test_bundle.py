"""A campaign as bytes: rebuilt the same from another folder, identified by its contents."""

from __future__ import annotations

import shutil
from pathlib import Path

from ground.campaign.bundle import bundle_of, campaign_of, materialise
from ground.campaign.plan import draw_run
from ground.campaign.spec import load_campaign

DATA = Path(__file__).with_name("data")


def test_a_bundle_holds_the_files_and_rebuilds_the_same_runs(tmp_path: Path) -> None:
    c = load_campaign(DATA / "small.toml")
    b = bundle_of(c)
    assert [name for name, _ in b.files] == ["short.toml", "small.toml"]
    assert b.campaign == "small.toml"
    path = materialise(b, folder=tmp_path)
    assert path.read_bytes() == (DATA / "small.toml").read_bytes()
    again = campaign_of(b)
    assert [draw_run(again, i) for i in range(c.runs)] == [draw_run(c, i) for i in range(c.runs)]
    assert materialise(b, folder=tmp_path) == path, "a second time writes nothing new"


def test_the_digest_follows_the_contents_not_the_folder(tmp_path: Path) -> None:
    for name in ("small.toml", "short.toml"):
        shutil.copy(DATA / name, tmp_path / name)
    here, there = (
        bundle_of(load_campaign(DATA / "small.toml")),
        bundle_of(load_campaign(tmp_path / "small.toml")),
    )
    assert here.digest == there.digest
    (tmp_path / "short.toml").write_text((DATA / "short.toml").read_text() + "\n# edited\n")
    assert bundle_of(load_campaign(tmp_path / "small.toml")).digest != here.digest
