"""Reading recordings back in tests: pyarrow via rerun.chunk.RrdReader, sorted by sim time."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
from rerun.chunk import RrdReader

from sitl.recording import SERIES


def read_column(path: Path, entity: str, component: str) -> tuple[np.ndarray, list[Any]]:
    """(sim times s, first instance of each row) of a temporal component, sorted by time."""
    t, rows = read_rows(path, entity, component)
    return t, [x[0] if isinstance(x, list) else x for x in rows]


def read_scalars(path: Path, entity: str) -> tuple[np.ndarray, np.ndarray]:
    """(sim times s, rows) of a vector Scalars plot entity, sorted by time."""
    ts, vs = [], []
    for ch in RrdReader(path).stream().filter(content=entity, is_static=False):
        rb = ch.to_record_batch()
        ts.append(rb.column("sim_time").cast(pa.int64()).to_numpy() / 1e9)
        col = rb.column("Scalars:scalars")
        vs.append(np.asarray(pc.list_flatten(col)).reshape(-1, len(col[0])))
    t, v = np.concatenate(ts), np.concatenate(vs)
    order = np.argsort(t, kind="stable")
    return t[order], v[order]


def read_scalar(path: Path, series: str) -> tuple[np.ndarray, np.ndarray]:
    """One named series ("/control/depth_m/actual") of a vector Scalars plot entity."""
    entity, leaf = series.rsplit("/", 1)
    t, v = read_scalars(path, entity)
    return t, v[:, SERIES[entity].index(leaf)]


def static_text(path: Path, entity: str) -> str:
    """The text of a static TextDocument."""
    for ch in RrdReader(path).stream().filter(content=entity, is_static=True):
        rb = ch.to_record_batch()
        return str(rb.column("TextDocument:text").to_pylist()[0])
    raise AssertionError(f"want static {entity} in {path}")


def read_rows(path: Path, entity: str, component: str) -> tuple[np.ndarray, list[Any]]:
    """(sim times s, whole rows: every instance) of a temporal component, sorted by time."""
    ts, vs = [], []
    for ch in RrdReader(path).stream().filter(content=entity, is_static=False):
        rb = ch.to_record_batch()
        if component not in rb.schema.names:
            continue
        ts.append(rb.column("sim_time").cast(pa.int64()).to_numpy() / 1e9)
        vs.extend(rb.column(component).to_pylist())
    t = np.concatenate(ts) if ts else np.empty(0)
    order = np.argsort(t, kind="stable")
    return t[order], [vs[i] for i in order]


def read_static(path: Path, entity: str, component: str) -> Any:
    """Every instance of a static component (e.g. a mesh's vertex positions)."""
    for ch in RrdReader(path).stream().filter(content=entity, is_static=True):
        rb = ch.to_record_batch()
        if component in rb.schema.names:
            return rb.column(component).to_pylist()[0]
    raise AssertionError(f"want static {component} on {entity} in {path}")


def entities(path: Path) -> set[str]:
    """Every entity path with data in the recording (not the blueprint)."""
    return {ch.entity_path for ch in RrdReader(path).stream()}


def rows_by_entity(path: Path) -> dict[str, list[str]]:
    """Every temporal and static row of the recording as sorted JSON, by entity (no row ids).

    Two recordings of the same data chunked differently (the file and a live stream) compare
    equal; ``/__properties`` (recording start time and the like) is left out.
    """
    out: dict[str, list[str]] = {}
    for ch in RrdReader(path).stream():
        if ch.entity_path == "/__properties":
            continue
        rb = ch.to_record_batch()
        cols = {}
        for name in rb.schema.names:
            if "RowId" in name:
                continue
            col = rb.column(name)
            cols[name] = (
                col.cast(pa.int64()) if pa.types.is_temporal(col.type) else col
            ).to_pylist()
        rows = out.setdefault(ch.entity_path, [])
        for i in range(rb.num_rows):
            rows.append(json.dumps({k: v[i] for k, v in cols.items()}, sort_keys=True))
    return {k: sorted(v) for k, v in out.items()}
