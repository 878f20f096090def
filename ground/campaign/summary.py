"""The terminal summary of a campaign: pass rates with 95 % intervals, metric percentiles.

The Wilson score interval (Wilson 1927; Brown, Cai & DasGupta 2001 recommend it over the
normal approximation, which collapses to [1, 1] when every run passes) for k passes of n:

    centre = (p + z^2 / 2n) / (1 + z^2 / n)
    half = z sqrt(p (1 - p) / n + z^2 / 4n^2) / (1 + z^2 / n)

with p = k / n and z = 1.96 for 95 %.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ground.tables import text_table

#: z of a two-sided 95 % interval.
Z95 = 1.959963984540054
PERCENTILES = (5, 50, 95)


@dataclass(frozen=True, slots=True, kw_only=True)
class Rate:
    """k of n, with its 95 % Wilson interval (fractions)."""

    k: int
    n: int
    low: float
    high: float

    @property
    def p(self) -> float:
        """The fraction k / n (NaN for n = 0)."""
        return self.k / self.n if self.n else math.nan

    def text(self) -> str:
        """``93.5 % [89.2, 96.2]``."""
        if not self.n:
            return "-"
        return f"{100 * self.p:5.1f} % [{100 * self.low:.1f}, {100 * self.high:.1f}]"


def wilson(k: int, n: int, *, z: float = Z95) -> Rate:
    """The Wilson score interval of k successes in n trials (module docstring)."""
    if n == 0:
        return Rate(k=0, n=0, low=math.nan, high=math.nan)
    p = k / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    # Clamped to contain p: at k = 0 or n the bound is p itself, up to rounding.
    return Rate(k=k, n=n, low=min(max(0.0, centre - half), p),
                high=max(min(1.0, centre + half), p))  # fmt: skip


def _number(x: float) -> str:
    if math.isnan(x):
        return "-"
    if math.isinf(x):
        return "never" if x > 0 else "-inf"
    return f"{x:.3g}" if abs(x) < 1000 else f"{x:.0f}"


def metric_label(name: str, manifest: Mapping[str, Any]) -> str:
    """``step 2 (depth 5 -> 15 m) depth_m overshoot``."""
    _, j, channel, metric = name.split(".")
    step = manifest["steps"][int(j) - 1]
    return f"step {j} ({step}) {channel} {metric}"


def summary_text(columns: Mapping[str, list[Any]], manifest: Mapping[str, Any]) -> str:
    """The summary of a campaign's rows (``columns``: column name -> values, one per run)."""
    runs = len(columns["run"])
    errors = sum(bool(e) for e in columns["error"])
    overall = wilson(sum(columns["passed"]), runs)
    lines = [
        f"{manifest['campaign']}: {runs} of {manifest['runs']} runs, {errors} error(s)",
        f"passed every check: {overall.k} of {runs}, {overall.text()} (95 % Wilson)",
        "",
    ]
    rows = [("check", "passed", "rate [95 % CI]")]
    for c in manifest["checks"]:
        passed = [bool(v) for v, e in zip(columns[f"{c['key']}.passed"], columns["error"],
                                          strict=True) if not e]  # fmt: skip
        rate = wilson(sum(passed), len(passed))
        rows.append((f"{c['key'][6:]:>2}. {c['name']}", f"{rate.k}/{rate.n}", rate.text()))
    lines += [*text_table(rows), ""]
    header = ("metric", *(f"p{q}" for q in PERCENTILES), "max", "n")
    mrows: list[tuple[str, ...]] = [header]
    for name in manifest["metrics"]:
        x = np.array(columns[name], dtype=np.float64)
        x = x[~np.isnan(x)]
        if x.size == 0:
            continue
        qs = np.percentile(x, PERCENTILES) if np.isfinite(x).all() else [
            float(np.percentile(x, q, method="inverted_cdf")) for q in PERCENTILES]  # fmt: skip
        mrows.append((metric_label(name, manifest), *(_number(float(q)) for q in qs),
                      _number(float(x.max())), str(x.size)))  # fmt: skip
    for name in (n for n in columns if n.startswith("nav.")):
        x = np.array(columns[name], dtype=np.float64)
        x = x[np.isfinite(x)]
        if x.size:
            mrows.append((name, *(_number(float(q)) for q in np.percentile(x, PERCENTILES)),
                          _number(float(x.max())), str(x.size)))  # fmt: skip
    if len(mrows) > 1:
        lines += text_table(mrows)
    return "\n".join(lines)
