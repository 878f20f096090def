"""sitl/mavlink/paramdefs.py: the documented parameter table is the generated one."""

from __future__ import annotations

from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.mavlink.paramdefs import DOC_BEGIN, DOC_END, default_table, markdown_table
from sitl.ocean import ContactAction
from sitl.vehicle.modes import Mode
from tests.sitl.sim_harness import Harness

DOC = Path(__file__).resolve().parents[3] / "docs" / "mavlink.md"


def test_docs_parameter_table_is_current():
    text = DOC.read_text()
    assert DOC_BEGIN in text, f"want the generated table markers in {DOC}"
    assert DOC_END in text, f"want the generated table markers in {DOC}"
    documented = text.split(DOC_BEGIN, 1)[1].split(DOC_END, 1)[0]
    table = [line for line in documented.splitlines() if line.startswith("|")]
    want = markdown_table(default_table()).splitlines()
    assert table == want, (
        f"{DOC.name}'s parameter table is stale: regenerate it with "
        "`python -m sitl.mavlink.paramdefs` (first difference: "
        f"{next((a, b) for a, b in zip(table + [''] * len(want), want, strict=False) if a != b)})"
    )


def test_every_parameter_has_a_meaning_and_a_valid_default():
    table = default_table()
    for i in range(len(table)):
        p, value = table.entry(i)
        assert p.doc, f"{p.name}: want a meaning"
        if p.live is None and not p.read_only:
            assert p.lo <= value <= p.hi, f"{p.name}: default {value} outside [{p.lo}, {p.hi}]"


def _set(h: Harness, name: str, value: float) -> tuple[float, list[str]]:
    h.take()
    h.feed(mavlink.MAVLink_param_set_message(1, 1, name.encode(), value,
                                             mavlink.MAV_PARAM_TYPE_INT8))  # fmt: skip
    (echo,) = h.take("PARAM_VALUE")
    return echo.param_value, [m.text for m in h.take("STATUSTEXT")]


def test_circle_radius_and_rate_set_the_holds_circle():
    h = Harness()
    value, said = _set(h, "CIRCLE_RADIUS", 500.0)
    assert value == 1000.0, "want the old value echoed: 5 m is inside the turning circle"
    assert said
    assert _set(h, "CIRCLE_RADIUS", 2500.0)[0] == 2500.0
    assert _set(h, "CIRCLE_RATE", -15.0)[0] == -15.0
    assert (h.core.settings.circle_radius_m, h.core.settings.circle_clockwise) == (25.0, False)
    assert h.command(176, 1, 7).result == 0  # CIRCLE
    item = h.core.circle._items[1]
    assert (item.radius_m, item.is_clockwise) == (25.0, False)


def _shallow_floor(tmp_path: Path) -> str:
    path = tmp_path / "shallow.toml"
    path.write_text(f"[seafloor]\ndepth_m = {FLOOR_M}\n")
    return str(path)


FLOOR_M = 6.0  # a seafloor the 10 m depth order runs into
CONTACT_WITHIN_S = 60.0  # a dive from the surface to 6 m at 1500 rpm takes about 20 s


def _dive_into_the_floor(h: Harness) -> list[str]:
    assert h.command(400, 1).result == 0
    assert h.command(176, 1, 4).result == 0  # GUIDED
    assert h.command(178, 1, -1, 25).result == 0  # 1500 rpm
    h.feed(mavlink.MAVLink_set_position_target_local_ned_message(
        0, 1, 1, 1, 0x0DFB, 0, 0, 10.0, 0, 0, 0, 0, 0, 0, 0, 0))  # fmt: skip
    h.take()
    texts: list[str] = []
    for _ in range(round(CONTACT_WITHIN_S)):
        h.run(1.0)
        texts += [m.text for m in h.take("STATUSTEXT")]
        if any(t.startswith("Bottom contact") for t in texts):
            break
    return texts


def test_fs_bottom_enable_takes_ardusub_failsafe_numbers():
    h = Harness()
    assert _set(h, "FS_BOTTOM_ENABLE", 1)[0] == 1.0
    assert h.core.settings.on_bottom_contact is ContactAction.WARN
    value, texts = _set(h, "FS_BOTTOM_ENABLE", 2)
    assert value == 1.0, f"want 2 (disarm) refused and 1 kept got {value}"
    assert any("want 0, 1 or 4" in t for t in texts), f"want the reason got {texts}"


def test_bottom_contact_aborts_to_the_surface_by_default(tmp_path: Path):
    h = Harness(environment=_shallow_floor(tmp_path))
    texts = _dive_into_the_floor(h)
    assert any(t.startswith("Bottom contact at") for t in texts), f"want a STATUSTEXT got {texts}"
    assert h.core.mode is Mode.SURFACE, f"want SURFACE (FS_BOTTOM_ENABLE 4) got {h.core.mode}"


def test_bottom_contact_warns_only_with_fs_bottom_enable_1(tmp_path: Path):
    h = Harness(environment=_shallow_floor(tmp_path))
    _set(h, "FS_BOTTOM_ENABLE", 1)
    texts = _dive_into_the_floor(h)
    assert any(t.startswith("Bottom contact at") for t in texts), f"want a STATUSTEXT got {texts}"
    assert h.core.mode is Mode.GUIDED, f"want GUIDED kept (warn only) got {h.core.mode}"
