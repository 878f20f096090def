"""sitl/mavlink/paramdefs.py: the documented parameter table is the generated one."""

from __future__ import annotations

from pathlib import Path

from sitl.mavlink.paramdefs import DOC_BEGIN, DOC_END, default_table, markdown_table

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
