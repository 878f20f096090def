"""sitl/mavlink/param_store.py: the parameter file round trip, skips, errors, atomic writes."""

from __future__ import annotations

from pathlib import Path

import pytest

from sitl.mavlink.param_store import HEADER, ParamFileError, ParamStore, default_path
from sitl.mavlink.parameters import INT8, REAL32, Param, ParamTable


def _table() -> ParamTable:
    return ParamTable([
        Param(name="A", ptype=REAL32, default=1.0, lo=0.0, hi=10.0),
        Param(name="B", ptype=INT8, default=2, lo=0, hi=4),
        Param(name="S", ptype=REAL32, default=1.0, lo=0.0, hi=10.0, persist=False),
    ])  # fmt: skip


def test_only_what_was_set_and_is_kept_is_written_and_read_back(tmp_path: Path):
    store = ParamStore(tmp_path / "p.parm")
    table = _table()
    table.set("A", 0.1)  # not representable exactly: repr keeps every bit
    table.set("S", 5.0)
    store.save(table)
    text = store.path.read_text()
    assert text.splitlines() == [HEADER, "A 0.1"]
    fresh = _table()
    loaded = store.load_into(fresh)
    assert (loaded.applied, loaded.skipped) == (1, ())
    assert fresh.get("A") == 0.1
    assert fresh.get("S") == 1.0
    assert not list(tmp_path.glob("*.tmp")), "want the temporary file renamed away"


def test_unknown_and_refused_values_are_skipped(tmp_path: Path):
    path = tmp_path / "p.parm"
    path.write_text("# comment\nA,3\nGONE 1\nB 9\n\n")
    table = _table()
    loaded = ParamStore(path).load_into(table)
    assert table.get("A") == 3.0, "Mission Planner's NAME,VALUE reads too"
    assert table.get("B") == 2.0, "a refused value leaves the default"
    assert loaded.skipped == ("GONE: unknown parameter", "B: value 9 outside [0, 4]")


def test_a_bad_line_names_file_and_line(tmp_path: Path):
    path = tmp_path / "p.parm"
    path.write_text("A 1\nA one\n")
    with pytest.raises(ParamFileError, match=r"p\.parm:2: want 'NAME VALUE'"):
        ParamStore(path).read()


def test_wipe_and_no_file(tmp_path: Path):
    store = ParamStore(tmp_path / "p.parm")
    assert store.read() == {}
    store.save(_table())
    assert store.exists()
    store.wipe()
    assert not store.exists()
    ParamStore(None).save(_table())  # --no-params: nothing, no error
    assert default_path(2) == Path("remus-sitl-I2.parm")
