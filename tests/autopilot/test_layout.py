"""Packed layouts: indices match the dataclasses, packing round-trips, the plant agrees."""

import dataclasses
import pickle

import numpy as np

import autopilot as ap
from autopilot import layout
from sitl.plant import kernel


def test_gain_indices_follow_the_gains_fields():
    g = ap.load_gains()
    names = [f.name for f in dataclasses.fields(ap.Gains)]
    assert len(names) == layout.N_GAINS, f"want {layout.N_GAINS} gains got {len(names)}"
    for i, name in enumerate(names):
        got = getattr(layout, f"G_{name.upper()}")
        assert got == i, f"want G_{name.upper()} = {i} got {got}"
        assert g.vector[i] == getattr(g, name), f"want vector[{i}] = {name}"
    assert not g.vector.flags.writeable, "want the packed gains read-only"


def test_gains_vector_survives_replace_and_pickle():
    g = ap.load_gains()
    h = g.replace(pitch_k1=3.0)
    assert h.vector[layout.G_PITCH_K1] == 3.0, f"want the replaced gain got {h.vector}"
    u = pickle.loads(pickle.dumps(h))
    assert np.array_equal(u.vector, h.vector), "want the vector rebuilt after unpickling"
    assert u == h, "want equal gains"


def test_state_and_setpoint_round_trip():
    s = np.linspace(0.1, 1.5, 15)
    modes = {"pitch_mode": ap.PitchMode.DEPTH, "yaw_mode": ap.YawMode.YAW_RATE,
             "speed_mode": ap.SpeedMode.SPEED}  # fmt: skip
    st = dataclasses.replace(ap.initial_state(s), **modes)
    v = layout.pack_state(st)
    assert v.shape == (layout.N_AP,), f"want {layout.N_AP} entries got {v.shape}"
    back = layout.unpack_state(v.copy())
    assert back == st, f"want {st} got {back}"
    sp = ap.Setpoint(pitch_mode=ap.PitchMode.PITCH, yaw_mode=ap.YawMode.HEADING, depth=3.0,
                     heading=1.0, delta_r=0.1)  # fmt: skip
    p = layout.pack_setpoint(sp)
    assert p[layout.SP_PITCH_MODE] == layout.PITCH_PITCH, f"got {p}"
    assert p[layout.SP_YAW_MODE] == layout.YAW_HEADING, f"got {p}"
    assert (p[layout.SP_DEPTH], p[layout.SP_HEADING], p[layout.SP_DELTA_R]) == (3.0, 1.0, 0.1)


def test_probe_rows_are_the_plant_kernel_rows():
    got = (kernel.ROW_F, kernel.ROW_DS, kernel.ROW_DR, kernel.ROW_DN)
    want = (layout.P_F, layout.P_DS, layout.P_DR, layout.P_DN)
    assert got == want, f"want the affine kernel's rows {want} got {got}"
