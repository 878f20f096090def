"""The results: a Parquet dataset that grows as runs finish and survives any interruption.

Layout of a campaign's output folder::

    OUT/manifest.json              what the columns mean: the campaign, its digest, checks
    OUT/rows/part-000001.parquet   rows, appended in parts as runs finish
    OUT/report.html                the report (``ground.campaign.report``)

Rows are buffered and written as a new part every ``FLUSH_ROWS`` rows or ``FLUSH_S`` wall
seconds, and when the campaign stops for any reason it can catch (done, Ctrl-C, an error). A
part is written under a temporary name and renamed into place, so a part either exists
whole or not at all, even after ``kill -9``: what was not yet written is simply not done,
and ``--resume`` runs it again (a run's row is a pure function of the campaign and its
index, so the rerun gives the same row). Readers keep one row per run index.

``pyarrow.dataset.dataset(OUT / "rows")`` (or pandas ``read_parquet``) reads the rows.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ground.campaign.columns import checks_of, schema_of
from ground.campaign.metrics import metric_columns
from ground.campaign.spec import Campaign
from ground.errors import GroundError

FLUSH_ROWS = 50
FLUSH_S = 2.0
MANIFEST = "manifest.json"
ROWS = "rows"
#: Key of the manifest in every part's Parquet schema metadata (the parts describe themselves).
METADATA_KEY = b"remus.campaign"


class ResultsError(GroundError):
    """An output folder that belongs to another campaign, or unreadable results."""


def manifest_of(campaign: Campaign, *, digest: str, label: str) -> dict[str, Any]:
    """What the results of ``campaign`` are: enough to read them without the files."""
    return {
        "campaign": campaign.name, "description": campaign.description, "file": label,
        "scenario": str(campaign.scenario.path), "digest": digest, "runs": campaign.runs,
        "seed": campaign.seed,
        "dispersions": [{"name": d.name, "unit": d.target.unit,
                         "distribution": type(d.distribution).__name__.lower()}
                        for d in campaign.dispersions],
        "checks": [{"key": c.key, "step": c.step, "name": c.name, "field": c.field,
                    "want": c.want} for c in checks_of(campaign)],
        "steps": [s.name for s in campaign.scenario.steps],
        "metrics": metric_columns(campaign.scenario),
        "columns": [{"name": n, "type": t} for n, t in schema_of(campaign)],
    }  # fmt: skip


def _schema(manifest: Mapping[str, Any]) -> Any:
    import pyarrow as pa

    types = {"int64": pa.int64(), "float64": pa.float64(), "bool": pa.bool_(),
             "string": pa.string()}  # fmt: skip
    fields = [pa.field(c["name"], types[c["type"]]) for c in manifest["columns"]]
    return pa.schema(fields, metadata={METADATA_KEY: json.dumps(manifest).encode()})


def open_output(out: Path, manifest: Mapping[str, Any], *, resume: bool) -> set[int]:
    """Prepare ``out`` for ``manifest``'s campaign; the runs already done there.

    Raises:
        ResultsError: ``out`` holds results and ``resume`` is False, or holds another
            campaign's (a changed file) results.
    """
    path = out / MANIFEST
    if path.exists():
        try:
            old = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise ResultsError(f"{path}: unreadable ({exc})") from None
        if old.get("digest") != manifest["digest"]:
            raise ResultsError(
                f"{out} holds results of {old.get('file')!r} as it was before (its files "
                "changed since): use another --out, or delete the folder"
            )
        if not resume:
            done = done_runs(out)
            raise ResultsError(f"{out} already holds {len(done)} run(s) of this campaign: "
                               "add --resume to continue it, or use another --out")  # fmt: skip
        return done_runs(out)
    try:
        (out / ROWS).mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{MANIFEST}.tmp")
        tmp.write_text(json.dumps(manifest, indent=1))
    except OSError as exc:
        raise ResultsError(f"cannot keep results in {out}: {exc.strerror or exc}") from None
    os.replace(tmp, path)
    return set()


def _parts(out: Path) -> list[Path]:
    return sorted((out / ROWS).glob("part-*.parquet"))


def done_runs(out: Path) -> set[int]:
    """The run indices with a row in ``out``."""
    import pyarrow.parquet as pq

    done: set[int] = set()
    for part in _parts(out):
        done.update(pq.read_table(part, columns=["run"]).column("run").to_pylist())
    return done


def read_rows(out: Path) -> Any:
    """Every row of ``out`` as a pyarrow Table, one per run, sorted by run index.

    Raises:
        ResultsError: no results in ``out``.
    """
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    parts = _parts(out)
    if not parts:
        raise ResultsError(f"{out}: no results (no {ROWS}/part-*.parquet)")
    table = pa.concat_tables([pq.read_table(p) for p in parts])
    table = table.take(pc.sort_indices(table, sort_keys=[("run", "ascending")]))
    runs = table.column("run").to_pylist()
    keep = [i for i, r in enumerate(runs) if i == 0 or runs[i - 1] != r]
    return table.take(keep)


def read_manifest(out: Path) -> dict[str, Any]:
    """The manifest of ``out``.

    Raises:
        ResultsError: none there.
    """
    try:
        manifest: dict[str, Any] = json.loads((out / MANIFEST).read_text())
    except (OSError, ValueError) as exc:
        raise ResultsError(f"{out}: not a campaign's results ({exc})") from None
    return manifest


class ResultWriter:
    """Appends rows to ``out`` in parts (see the module docstring)."""

    def __init__(self, out: Path, manifest: Mapping[str, Any]) -> None:
        self.out = out
        self.written = 0  # rows written by this writer
        self._schema = _schema(manifest)
        self._buffer: list[dict[str, Any]] = []
        self._last_flush = time.monotonic()
        parts = _parts(self.out)
        self._next = int(parts[-1].stem.split("-")[1]) + 1 if parts else 1

    def add(self, row: Mapping[str, Any]) -> None:
        """Buffer one row; write a part when enough rows or time have gathered."""
        self._buffer.append(dict(row))
        due = time.monotonic() - self._last_flush >= FLUSH_S
        if len(self._buffer) >= FLUSH_ROWS or due:
            self.flush()

    def flush(self) -> None:
        """Write the buffered rows as one part (atomically), if there are any."""
        self._last_flush = time.monotonic()
        if not self._buffer:
            return
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.Table.from_pylist(self._buffer, schema=self._schema)
        part = self.out / ROWS / f"part-{self._next:06d}.parquet"
        tmp = part.with_name(f".{part.name}.{os.getpid()}.tmp")
        pq.write_table(table, tmp)
        os.replace(tmp, part)
        self._next += 1
        self.written += len(self._buffer)
        self._buffer.clear()


def column_values(table: Any, names: Sequence[str]) -> dict[str, list[Any]]:
    """Some columns of a results table as Python lists."""
    return {n: table.column(n).to_pylist() for n in names}
