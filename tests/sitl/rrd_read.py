"""Reading recordings back in tests: pyarrow via rerun.chunk.RrdReader, sorted by sim time."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
from rerun.chunk import RrdReader

from sitl.recording import SERIES


def read_column(path: Path, entity: str, component: str) -> tuple[np.ndarray, list[Any]]:
    """(sim times s, values) of a temporal component, sorted by time."""
    ts, vs = [], []
    for ch in RrdReader(path).stream().filter(content=entity, is_static=False):
        rb = ch.to_record_batch()
        if component not in rb.schema.names:
            continue
        ts.append(rb.column("sim_time").cast(pa.int64()).to_numpy() / 1e9)
        vs.extend(x[0] if isinstance(x, list) else x for x in rb.column(component).to_pylist())
    t = np.concatenate(ts) if ts else np.empty(0)
    order = np.argsort(t, kind="stable")
    return t[order], [vs[i] for i in order]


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
