"""``remus-ground campaign FILE``: run a campaign, save every row, summarise, report.

Importing this module is cheap (the simulator loads when a campaign runs), so
``remus-ground``'s parser can include the subcommand. Exit codes: 0 every run of the
campaign is done and none raised (failing checks are results, not errors); 1 a run raised,
runs remain (``--limit``), or a bad file or option; 130 interrupted (``--resume`` goes on).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any, TextIO

DEFAULT_OUT = Path("runs")
#: Failing runs listed at the end (all of them are in the report and the results).
LIST_FAILURES = 20


def add_parser(sub: Any) -> None:
    """Add ``campaign`` to remus-ground's subcommands."""
    p = sub.add_parser("campaign", help="run a campaign of seeded, dispersed runs of a scenario")
    p.add_argument("campaign", type=Path, metavar="FILE", help="campaign file (TOML)")
    p.add_argument("--out", type=Path, metavar="DIR",
                   help="results folder (default runs/campaign-<name>)")  # fmt: skip
    p.add_argument("--resume", action="store_true",
                   help="continue the campaign saved in the results folder")  # fmt: skip
    p.add_argument("--sitl", action="store_true",
                   help="fly each run against a SITL process over UDP (lock-step) instead of "
                   "headless in process")  # fmt: skip
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_count, metavar="N",
                       help="local worker processes (default: one per core)")  # fmt: skip
    where.add_argument("--scheduler", metavar="URL",
                       help="run on a Dask cluster, e.g. tcp://HOST:8786")  # fmt: skip
    where.add_argument("--dask-workers", type=_count, metavar="N",
                       help="run on a local Dask cluster of N worker processes")  # fmt: skip
    p.add_argument("--limit", type=_count, metavar="N",
                   help="run at most N of the runs not done yet, then stop")  # fmt: skip
    p.add_argument("--report-only", action="store_true",
                   help="only summarise and report the results saved so far")  # fmt: skip
    p.add_argument("--no-report", action="store_true", help="do not write report.html")


def _count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"want a whole number >= 1, got {text!r}")
    return value


def replay_command(scenario: Path, campaign: Path) -> str:
    """The command that replays one run (``{run}`` in place of its index)."""

    def shown(p: Path) -> str:
        rel = os.path.relpath(p.resolve())
        return rel if not rel.startswith("..") else str(p.resolve())

    return f"remus-ground run {shown(scenario)} --replay {shown(campaign)} {{run}}"


def _backend(args: argparse.Namespace) -> Any:
    from ground.campaign import backends

    if args.scheduler or args.dask_workers:
        return backends.DaskBackend(scheduler=args.scheduler, workers=args.dask_workers)
    return backends.LocalPool(args.workers)


def _fly(args: argparse.Namespace, campaign: Any, out: Path, *, err: TextIO) -> int:
    """Run what is left of the campaign into ``out``; the exit code so far."""
    from ground.campaign import results
    from ground.campaign.bundle import bundle_of
    from ground.campaign.progress import Progress

    bundle = bundle_of(campaign)
    manifest = results.manifest_of(campaign, digest=bundle.digest, label=str(args.campaign))
    done = results.open_output(out, manifest, resume=args.resume)
    todo = [i for i in range(campaign.runs) if i not in done][: args.limit]
    backend = _backend(args)
    how = "against SITL processes" if args.sitl else "headless"
    where = "Dask" if args.scheduler or args.dask_workers else "local pool"
    print(f"campaign {campaign.name}: {len(todo)} of {campaign.runs} runs to go ({len(done)} "
          f"saved), {how}, {where} of {backend.workers} worker(s); results in {out}",
          file=err, flush=True)  # fmt: skip
    dashboard = getattr(backend, "dashboard", None)
    if dashboard:
        print(f"Dask dashboard: {dashboard}", file=err, flush=True)
    writer = results.ResultWriter(out, manifest)
    progress = Progress(
        total=len(todo),
        out=err,
        tty=err.isatty(),
        replay=replay_command(campaign.scenario.path, args.campaign),
    )
    errors = 0
    try:
        for row in backend.rows(bundle, todo, sitl=args.sitl):
            writer.add(row)
            progress.add(row)
            errors += bool(row["error"])
    except KeyboardInterrupt:
        writer.flush()
        print(f"\ninterrupted: {len(done) + writer.written} of {campaign.runs} runs saved in "
              f"{out}; continue with --resume", file=err, flush=True)  # fmt: skip
        return 130
    finally:
        writer.flush()
        backend.close()
    progress.finish()
    left = campaign.runs - len(done) - writer.written
    return 1 if errors or left else 0


def _conclude(args: argparse.Namespace, campaign: Any, out: Path, *, code: int) -> int:
    """Summary, failing runs and the report of everything saved in ``out``."""
    from ground.campaign import results
    from ground.campaign.summary import summary_text

    table = results.read_rows(out)
    manifest = results.read_manifest(out)
    cols = {n: table.column(n).to_pylist() for n in table.column_names}
    print("\n" + summary_text(cols, manifest))
    replay = replay_command(campaign.scenario.path, args.campaign)
    failing = [r for r, ok in zip(cols["run"], cols["passed"], strict=True) if not ok]
    if failing:
        print(f"\n{len(failing)} failing run(s); replay one alone, with a recording:")
        for run in failing[:LIST_FAILURES]:
            print("  " + replay.format(run=run))
        if len(failing) > LIST_FAILURES:
            print(f"  ... {len(failing) - LIST_FAILURES} more in the report")
    if not args.no_report:
        from ground.campaign.report import write_report

        path = out / "report.html"
        write_report(path, cols, manifest, replay=replay)
        print(f"\nreport: {path}\nresults: {out / results.ROWS} (Parquet)")
    return code


def _require(modules: tuple[str, ...]) -> None:
    import importlib.util

    from ground.errors import GroundError

    missing = [m for m in modules if importlib.util.find_spec(m) is None]
    if missing:
        raise GroundError(f"campaigns need {', '.join(missing)}: "
                          "pip install 'remus-sitl[campaign]'")  # fmt: skip


def main_campaign(args: argparse.Namespace) -> int:
    """``remus-ground campaign``: run (or with --report-only, report) a campaign."""
    from ground.campaign.spec import load_campaign

    dask = ("distributed",) if args.scheduler or args.dask_workers else ()
    _require(("pyarrow", *(() if args.no_report else ("matplotlib",)), *dask))
    campaign = load_campaign(args.campaign)
    out = args.out or DEFAULT_OUT / f"campaign-{campaign.name}"
    code = 0 if args.report_only else _fly(args, campaign, out, err=sys.stderr)
    if code == 130:
        return code
    return _conclude(args, campaign, out, code=code)


def replay_args(campaign: Path, run: str) -> tuple[str, list[str]]:
    """The SITL module and arguments that build run ``run`` of ``campaign`` (for --replay).

    Raises:
        ValueError: ``run`` is not a run of the campaign.
    """
    from ground.campaign.execute import HOST_MODULE
    from ground.campaign.plan import draw_run
    from ground.campaign.spec import load_campaign

    loaded = load_campaign(campaign)
    try:
        index = int(run)
        draw = draw_run(loaded, index)
    except (ValueError, IndexError):
        raise ValueError(f"--replay: run {run!r} is not a run of {campaign} "
                         f"(0..{loaded.runs - 1})") from None  # fmt: skip
    values = ", ".join(f"{k} = {v:.6g}" for k, v in draw.values)
    print(
        f"campaign {loaded.name} run {index}: seed {draw.seed}" + (f", {values}" if values else ""),
        flush=True,
    )
    return HOST_MODULE, ["--campaign", str(campaign), "--run", str(index)]
