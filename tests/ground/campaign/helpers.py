"""Shared by the campaign tests: comparing rows apart from what is not deterministic."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from ground.campaign.columns import NONDETERMINISTIC


def row_differences(got: Mapping[str, Any], want: Mapping[str, Any]) -> list[str]:
    """Columns where two rows of one run differ (NaN equals NaN; wall time, worker ignored)."""
    out = []
    for key in want:
        if key in NONDETERMINISTIC:
            continue
        a, b = got.get(key), want[key]
        same = a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a)
                          and math.isnan(b))  # fmt: skip
        if not same:
            out.append(f"{key}: want {b!r} got {a!r}")
    return out


def assert_same_rows(got: Sequence[Mapping[str, Any]], want: Sequence[Mapping[str, Any]],
                     what: str) -> None:  # fmt: skip
    """Every run's row equal (sorted by run index)."""
    g = sorted(got, key=lambda r: r["run"])
    w = sorted(want, key=lambda r: r["run"])
    assert [r["run"] for r in g] == [r["run"] for r in w], f"{what}: want the same runs"
    for a, b in zip(g, w, strict=True):
        diff = row_differences(a, b)
        assert not diff, f"{what}: run {b['run']} differs: {diff[:5]}"


def wait_with_parent_watch(parent: int, poll_s: float) -> None:
    """A worker process's body: watch ``parent`` (``exit_with_parent``), then wait a minute."""
    import time

    from ground.campaign.backends import exit_with_parent

    exit_with_parent(parent, poll_s=poll_s)
    time.sleep(60.0)
