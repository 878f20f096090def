"""The HTML report of a campaign: one self-contained file (PNG figures embedded, no links).

What it shows, top to bottom:

1. the pass rate of every check with its 95 % Wilson interval;
2. sensitivities at a glance: Spearman's rank correlation of every metric with every
   dispersed value (a heat map: which dispersion drives which response);
3. scatter plots against each dispersed value, runs that passed in blue, runs that failed
   in red: the measured value of every check some runs failed (what makes them fail), then
   per stepped channel each metric;
4. histograms of every metric (runs that never settled are counted in the title);
5. the failing runs, each with its values and the command that replays it with a recording.

matplotlib (Agg, no display) draws the figures; numpy computes the statistics.
"""

from __future__ import annotations

import base64
import html
import io
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ground.campaign.columns import failure_reason
from ground.campaign.metrics import metric_unit
from ground.campaign.summary import metric_label, summary_text, wilson

PASS, FAIL = "#1f77b4", "#d62728"
DPI = 110
#: Failing runs listed in the report's table (the rest: the results have them all).
MAX_LISTED = 200


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9,
                         "axes.spines.top": False, "axes.spines.right": False})  # fmt: skip
    return plt


def _png(fig: Any) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, bbox_inches="tight")
    _plt().close(fig)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def ranks(x: np.ndarray) -> np.ndarray:
    """Ranks 1..n of x, ties given their average rank."""
    order = np.argsort(x, kind="stable")
    r = np.empty(len(x), dtype=np.float64)
    r[order] = np.arange(1, len(x) + 1, dtype=np.float64)
    values, inverse = np.unique(x, return_inverse=True)
    if len(values) < len(x):  # average the ranks of equal values
        r = np.bincount(inverse, weights=r)[inverse] / np.bincount(inverse)[inverse]
    return r


def spearman(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's rank correlation over the pairs where both are finite (NaN if < 3)."""
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3:
        return math.nan
    rx, ry = ranks(x[ok]), ranks(y[ok])
    sx, sy = rx.std(), ry.std()
    return float(((rx - rx.mean()) * (ry - ry.mean())).mean() / (sx * sy)) if sx and sy else 0.0


def _checks_figure(cols: Mapping[str, list[Any]], manifest: Mapping[str, Any]) -> str:
    plt = _plt()
    checks = manifest["checks"]
    fig, ax = plt.subplots(figsize=(8.0, 0.35 * len(checks) + 0.9))
    ok = [not e for e in cols["error"]]
    for i, c in enumerate(checks):
        passed = [bool(p) for p, good in zip(cols[f"{c['key']}.passed"], ok, strict=True) if good]
        r = wilson(sum(passed), len(passed))
        ax.barh(i, 100 * r.p, color=PASS if r.k == r.n else FAIL, height=0.6)
        ax.errorbar(100 * r.p, i, xerr=[[100 * (r.p - r.low)], [100 * (r.high - r.p)]],
                    color="black", capsize=3, lw=1)  # fmt: skip
        ax.text(1, i, f"{100 * r.p:.1f} %", va="center", color="white", fontsize=8)
    ax.set_yticks(range(len(checks)), [f"{c['key'][6:]}. {c['name']}" for c in checks])
    ax.invert_yaxis()
    ax.set_xlim(0, 100)
    ax.set_xlabel("runs passing (%), with 95 % Wilson interval")
    return _png(fig)


def _finite_metrics(cols: Mapping[str, list[Any]], manifest: Mapping[str, Any]) -> list[str]:
    out = []
    for name in manifest["metrics"]:
        x = np.array(cols[name], dtype=np.float64)
        if np.isfinite(x).sum() >= 2 and np.nanstd(x[np.isfinite(x)]) > 0:
            out.append(name)
    return out


def _sensitivity_figure(cols: Mapping[str, list[Any]], metrics: Sequence[str],
                        dispersions: Sequence[str]) -> str:  # fmt: skip
    plt = _plt()
    rho = np.array([[spearman(np.array(cols[d], dtype=np.float64),
                              np.array(cols[m], dtype=np.float64)) for d in dispersions]
                    for m in metrics])  # fmt: skip
    fig, ax = plt.subplots(figsize=(1.2 * len(dispersions) + 4.5, 0.28 * len(metrics) + 1.4))
    im = ax.imshow(rho, cmap="RdBu_r", vmin=-1, vmax=1, aspect="auto")
    for (i, j), v in np.ndenumerate(rho):
        if math.isfinite(v):
            ax.text(j, i, f"{v:+.2f}", ha="center", va="center", fontsize=7,
                    color="white" if abs(v) > 0.6 else "black")  # fmt: skip
    ax.set_xticks(range(len(dispersions)), dispersions, rotation=20, ha="right")
    ax.set_yticks(range(len(metrics)), [m.removeprefix("step.") for m in metrics])
    fig.colorbar(im, ax=ax, label="Spearman rank correlation", shrink=0.8)
    return _png(fig)


def _scatter_figure(cols: Mapping[str, list[Any]], metrics: Mapping[str, str],
                    dispersions: Sequence[str], manifest: Mapping[str, Any]) -> str:  # fmt: skip
    """Each column of ``metrics`` (column -> y label) against each dispersed value."""
    plt = _plt()
    passed = np.array(cols["passed"], dtype=bool)
    fig, axes = plt.subplots(
        len(metrics),
        len(dispersions),
        squeeze=False,
        figsize=(2.6 * len(dispersions) + 0.6, 2.0 * len(metrics)),
    )
    units = {d["name"]: d["unit"] for d in manifest["dispersions"]}
    for i, (m, label) in enumerate(metrics.items()):
        y = np.array(cols[m], dtype=np.float64)
        for j, d in enumerate(dispersions):
            ax, x = axes[i, j], np.array(cols[d], dtype=np.float64)
            for mask, colour in ((passed, PASS), (~passed, FAIL)):
                ax.scatter(x[mask], np.where(np.isinf(y), np.nan, y)[mask], s=7, c=colour,
                           alpha=0.7, linewidths=0)  # fmt: skip
            if i == len(metrics) - 1:
                ax.set_xlabel(f"{d} ({units.get(d) or '-'})")
            if j == 0:
                ax.set_ylabel(label)
            ax.yaxis.set_major_locator(plt.MaxNLocator(nbins=4))
    fig.tight_layout()
    return _png(fig)


def _metric_axis(column: str) -> str:
    """``overshoot (m)`` for ``step.J.depth_m.overshoot``."""
    what = column.split(".", 3)[3].removesuffix("_s").replace("_", " ")
    return f"{what} ({metric_unit(column)})"


def _spread_checks(cols: Mapping[str, list[Any]], manifest: Mapping[str, Any]) -> dict[str, str]:
    """Value columns of the checks that failed in some runs and passed in others (numbers)."""
    out = {}
    for c in manifest["checks"]:
        passed, values = cols[f"{c['key']}.passed"], cols.get(f"{c['key']}.value", [])
        numeric = values and all(isinstance(v, float | int) and not isinstance(v, bool)
                                 for v in values)  # fmt: skip
        if numeric and 0 < sum(map(bool, passed)) < len(passed):
            out[f"{c['key']}.value"] = f"check {c['key'][6:]}: {c['field']}"
    return out


def _histogram_figure(cols: Mapping[str, list[Any]], metrics: Sequence[str]) -> str:
    plt = _plt()
    per_row = 4
    n_rows = math.ceil(len(metrics) / per_row)
    fig, axes = plt.subplots(n_rows, per_row, squeeze=False, figsize=(11, 2.1 * n_rows))
    passed = np.array(cols["passed"], dtype=bool)
    for k, ax in enumerate(axes.flat):
        if k >= len(metrics):
            ax.axis("off")
            continue
        y = np.array(cols[metrics[k]], dtype=np.float64)
        never = int(np.isinf(y).sum())
        good = np.isfinite(y)
        bins = np.histogram_bin_edges(y[good], bins=20) if good.any() else 10
        ax.hist([y[good & passed], y[good & ~passed]], bins=bins, stacked=True,
                color=[PASS, FAIL], label=["passed", "failed"])  # fmt: skip
        title = f"{metrics[k].removeprefix('step.')} ({metric_unit(metrics[k])})"
        ax.set_title(title + (f", {never} never" if never else ""), fontsize=8)
        ax.xaxis.set_major_locator(plt.MaxNLocator(nbins=4))
        ax.tick_params(axis="x", labelsize=7)  # small numbers have long labels
    axes.flat[0].legend(fontsize=7, frameon=False)
    fig.tight_layout()
    return _png(fig)


def _failures_html(cols: Mapping[str, list[Any]], manifest: Mapping[str, Any],
                   replay: str) -> str:  # fmt: skip
    failing = [i for i, p in enumerate(cols["passed"]) if not p]
    if not failing:
        return "<p>No run failed.</p>"
    names = [d["name"] for d in manifest["dispersions"]]
    head = "".join(f"<th>{html.escape(h)}</th>" for h in ["run", *names, "failed", "replay"])
    body = []
    for i in failing[:MAX_LISTED]:
        why = html.escape(failure_reason({k: col[i] for k, col in cols.items()}))
        cells = [str(cols["run"][i]), *(f"{cols[n][i]:.4g}" for n in names), why,
                 f"<code>{html.escape(replay.format(run=cols['run'][i]))}</code>"]  # fmt: skip
        body.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
    more = f"<p>... and {len(failing) - MAX_LISTED} more.</p>" if len(failing) > MAX_LISTED else ""
    return f"<table><tr>{head}</tr>{''.join(body)}</table>{more}"


_CSS = """body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}
h1{font-size:1.5em}h2{font-size:1.2em;margin-top:2em;border-bottom:1px solid #ccc}
pre{background:#f6f6f6;padding:.8em;overflow-x:auto;font-size:.85em}img{max-width:100%}
table{border-collapse:collapse;font-size:.85em}td,th{border:1px solid #ddd;padding:2px 6px}
code{font-size:.95em}"""


def write_report(path: Path, cols: Mapping[str, list[Any]], manifest: Mapping[str, Any], *,
                 replay: str) -> None:  # fmt: skip
    """Write the HTML report of a campaign's rows to ``path`` (see the module docstring)."""
    dispersions = [d["name"] for d in manifest["dispersions"]
                   if np.nanstd(np.array(cols[d["name"]], dtype=np.float64)) > 0]  # fmt: skip
    metrics = _finite_metrics(cols, manifest)
    parts = [
        f"<h1>Campaign {html.escape(manifest['campaign'])}</h1>",
        f"<p>{html.escape(manifest['description'])}</p>",
        f"<pre>{html.escape(summary_text(cols, manifest))}</pre>",
        "<h2>Checks</h2>",
        f'<img src="{_checks_figure(cols, manifest)}">',
    ]
    if dispersions and metrics:
        parts += ["<h2>Sensitivities</h2>",
                  "<p>Spearman rank correlation of each metric with each dispersed value "
                  "(+1: the metric grows with the value; 0: no monotonic relation).</p>",
                  f'<img src="{_sensitivity_figure(cols, metrics, dispersions)}">',
                  "<h2>Metrics against the dispersed values</h2>",
                  "<p>Blue: the run passed every check; red: it failed.</p>"]  # fmt: skip
        if checked := _spread_checks(cols, manifest):
            figure = _scatter_figure(cols, checked, dispersions, manifest)
            parts += ["<h3>Checks that some runs failed: the measured value</h3>",
                      f'<img src="{figure}">']  # fmt: skip
        for prefix in dict.fromkeys(m.rsplit(".", 1)[0] for m in metrics):
            group = {m: _metric_axis(m) for m in metrics if m.startswith(prefix + ".")}
            title = html.escape(metric_label(next(iter(group)), manifest).rsplit(" ", 1)[0])
            figure = _scatter_figure(cols, group, dispersions, manifest)
            parts += [f"<h3>{title}</h3>", f'<img src="{figure}">']
    if metrics:
        parts += ["<h2>Distributions</h2>", f'<img src="{_histogram_figure(cols, metrics)}">']
    parts += ["<h2>Failing runs</h2>", _failures_html(cols, manifest, replay)]
    doc = (f"<!doctype html><html><head><meta charset='utf-8'><title>Campaign "
           f"{html.escape(manifest['campaign'])}</title><style>{_CSS}</style></head><body>"
           + "\n".join(parts) + "</body></html>")  # fmt: skip
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(doc, encoding="utf-8")
    tmp.replace(path)
