"""sitl/mavlink/live_snapshot.py: a snapshot computed field by field equals a full one."""

from __future__ import annotations

import pickle
from dataclasses import fields

from sitl.mavlink.encoders import ENCODERS
from sitl.mavlink.framing import frame
from sitl.mavlink.live_snapshot import FIELDS, LiveSnapshot
from sitl.mavlink.snapshot import Snapshot
from tests.sitl.sim_harness import flying


def test_every_snapshot_field_has_a_live_getter():
    want = {f.name for f in fields(Snapshot)}
    assert set(FIELDS) == want, f"want getters for {sorted(want ^ set(FIELDS))}"


def test_fields_read_in_any_order_equal_the_full_snapshot():
    h = flying(1.5)
    full = h.sim.snapshot()
    live = LiveSnapshot(h.sim)
    assert isinstance(live, Snapshot)
    for name in reversed(list(FIELDS)):  # lon before lat, the IMU first
        got, want = pickle.dumps(getattr(live, name)), pickle.dumps(getattr(full, name))
        assert got == want, f"{name}: want {getattr(full, name)} got {getattr(live, name)}"
        assert getattr(live, name) is getattr(live, name), f"{name}: want it kept, not recomputed"


def test_every_encoder_packs_the_same_from_a_live_snapshot():
    h = flying(1.5)
    full = h.sim.snapshot()
    for msgid, enc in ENCODERS.items():
        a, b = enc(LiveSnapshot(h.sim)), enc(full)
        a, b = (a if isinstance(a, list) else [a]), (b if isinstance(b, list) else [b])
        got = [frame(msgid, v, 0, 1, 1) if v is not None else None for v in a]
        want = [frame(msgid, v, 0, 1, 1) if v is not None else None for v in b]
        assert got == want, f"message {msgid}: want {want} got {got}"
