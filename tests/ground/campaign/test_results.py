"""The Parquet dataset: parts written whole, one row per run, resumable, never mixed up."""

from __future__ import annotations

from pathlib import Path

import pytest

from ground.campaign import results
from ground.campaign.bundle import bundle_of
from ground.campaign.execute import failed_row
from ground.campaign.spec import load_campaign

DATA = Path(__file__).with_name("data")


def _manifest() -> tuple[dict[str, object], object]:
    c = load_campaign(DATA / "small.toml")
    b = bundle_of(c)
    return results.manifest_of(c, digest=b.digest, label="small.toml"), b


def test_rows_are_written_in_parts_and_read_back_once_per_run(tmp_path: Path) -> None:
    manifest, bundle = _manifest()
    assert results.open_output(tmp_path, manifest, resume=False) == set()
    writer = results.ResultWriter(tmp_path, manifest)
    rows = [failed_row(bundle, i, f"e{i}") for i in (2, 0, 1)]  # type: ignore[arg-type]
    for row in rows[:2]:
        writer.add(row)
    writer.flush()
    writer.add(rows[2])
    writer.add(rows[0])  # a run saved twice (it cannot happen, but readers must cope)
    writer.flush()
    assert len(list((tmp_path / "rows").glob("part-*.parquet"))) == 2
    assert results.done_runs(tmp_path) == {0, 1, 2}
    table = results.read_rows(tmp_path)
    assert table.column("run").to_pylist() == [0, 1, 2]
    assert table.column("error").to_pylist() == ["e0", "e1", "e2"]
    assert table.schema.metadata[results.METADATA_KEY], "the parts describe themselves"
    assert not list((tmp_path / "rows").glob(".*tmp")), "no temporary file left"


def test_a_folder_with_results_needs_resume_and_the_same_campaign(tmp_path: Path) -> None:
    manifest, bundle = _manifest()
    results.open_output(tmp_path, manifest, resume=False)
    writer = results.ResultWriter(tmp_path, manifest)
    writer.add(failed_row(bundle, 3, "x"))  # type: ignore[arg-type]
    writer.flush()
    with pytest.raises(results.ResultsError, match="add --resume"):
        results.open_output(tmp_path, manifest, resume=False)
    assert results.open_output(tmp_path, manifest, resume=True) == {3}
    other = dict(manifest, digest="0" * 64)
    with pytest.raises(results.ResultsError, match="its files changed since"):
        results.open_output(tmp_path, other, resume=True)
    with pytest.raises(results.ResultsError, match="no results"):
        results.read_rows(tmp_path / "elsewhere")


def test_a_folder_that_cannot_be_made_is_one_clear_error(tmp_path: Path) -> None:
    manifest, _ = _manifest()
    (tmp_path / "file").write_text("not a folder")
    with pytest.raises(results.ResultsError,
                       match=r"cannot keep results in .*file/out: Not a directory"):  # fmt: skip
        results.open_output(tmp_path / "file" / "out", manifest, resume=False)
