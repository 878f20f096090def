"""``remus-ground campaign`` end to end: results nobody loses, reports, replays, errors."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ground.campaign.bundle import bundle_of
from ground.campaign.execute import execute
from ground.campaign.results import FLUSH_S, read_rows
from ground.campaign.spec import load_campaign
from tests.ground.campaign.helpers import assert_same_rows
from tests.ground.signals import default_sigint
from tests.sitl.rrd_read import read_scalars

ROOT = Path(__file__).resolve().parents[3]
DATA = Path(__file__).with_name("data")
#: Wall seconds a campaign command may take (generous: a first run compiles kernels).
RUN_S = 300.0
#: Wall seconds to wait for the first saved part before interrupting.
PART_S = 120.0


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ground", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=RUN_S, env=_env())  # fmt: skip


def _env() -> dict[str, str]:
    return dict(os.environ, PYTHONPATH=str(ROOT))


def _campaign(tmp_path: Path, runs: int) -> Path:
    (tmp_path / "short.toml").write_text((DATA / "short.toml").read_text())
    path = tmp_path / "camp.toml"
    path.write_text((DATA / "small.toml").read_text().replace("runs = 4", f"runs = {runs}"))
    return path


#: Runs of the interrupted campaign (enough that some are left when the first part is saved).
INTERRUPTED_RUNS = 8


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> list[dict[str, Any]]:
    """The rows of runs 0..INTERRUPTED_RUNS-1, in this process (a run's row does not depend
    on how many runs its campaign has: the campaigns below share them)."""
    path = _campaign(tmp_path_factory.mktemp("reference"), INTERRUPTED_RUNS)
    bundle = bundle_of(load_campaign(path))
    return [execute(bundle, i) for i in range(INTERRUPTED_RUNS)]


def _rows(out: Path) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = read_rows(out).to_pylist()
    return rows


def _runs_in_parts(out: Path) -> list[int]:
    import pyarrow.parquet as pq

    return sorted(r for p in (out / "rows").glob("part-*.parquet")
                  for r in pq.read_table(p).column("run").to_pylist())  # fmt: skip


@pytest.mark.slow
def test_a_limited_campaign_resumes_without_repeating_a_run(
    tmp_path: Path, reference: list[dict[str, Any]]
) -> None:
    camp, out = _campaign(tmp_path, 4), tmp_path / "out"
    first = _cli("campaign", str(camp), "--out", str(out), "--limit", "2", "--workers", "2",
                 "--no-report", cwd=tmp_path)  # fmt: skip
    assert first.returncode == 1, f"want exit 1 (runs left) got {first.returncode}: {first.stderr}"
    assert len(_runs_in_parts(out)) == 2
    again = _cli("campaign", str(camp), "--out", str(out), cwd=tmp_path)
    assert again.returncode == 1, "want a refusal without --resume"
    assert "add --resume" in again.stderr, again.stderr
    assert again.stderr.count("\n") == 1, f"want one line got {again.stderr!r}"
    done = _cli("campaign", str(camp), "--out", str(out), "--resume", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert _runs_in_parts(out) == [0, 1, 2, 3], "every run exactly once"
    assert_same_rows(_rows(out), reference[:4], "limited, then resumed")
    assert "passed every check: " in done.stdout
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= 4, "want the figures embedded"
    assert "http" not in html.replace("http-equiv", ""), "want a self-contained report"


@pytest.mark.slow
@pytest.mark.parametrize("how", [signal.SIGINT, signal.SIGKILL], ids=["ctrl-c", "kill-9"])
def test_an_interrupted_campaign_loses_and_repeats_nothing(
    tmp_path: Path, how: int, reference: list[dict[str, Any]]
) -> None:
    runs = INTERRUPTED_RUNS
    camp, out = _campaign(tmp_path, runs), tmp_path / "out"
    cmd = [sys.executable, "-m", "ground", "campaign", str(camp), "--out", str(out),
           "--workers", "2", "--no-report"]  # fmt: skip
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=default_sigint)  # fmt: skip
    # Interrupt once the first run is reported done, with runs still to do. (Waiting for the
    # first part instead raced the clock: a part is written when a row arrives 2 s after the
    # start, by when a fast machine has done every run.)
    early = ""
    while not (line := proc.stderr.readline()).startswith("runs ") and line:
        early += line
    assert line, f"the campaign ended without a progress line: {early}"
    early += line
    if how == signal.SIGKILL:  # kill -9 saves nothing more, so a part must be on disk first:
        os.killpg(proc.pid, signal.SIGSTOP)  # hold every process of it past the flush time,
        time.sleep(FLUSH_S)
        os.killpg(proc.pid, signal.SIGCONT)  # so the next row writes a part at once
        deadline = time.monotonic() + PART_S
        while not list((out / "rows").glob("part-*.parquet")) and time.monotonic() < deadline:
            assert proc.poll() is None, f"the campaign ended early: {proc.communicate()}"
            time.sleep(0.01)
    os.killpg(proc.pid, how)  # the whole process group, as Ctrl-C in a terminal does
    _, err = proc.communicate(timeout=RUN_S)
    err = early + err
    saved = _runs_in_parts(out)
    assert len(saved) == len(set(saved)), f"want no run saved twice got {saved}"
    assert 0 < len(saved) < runs, f"want an interrupted campaign got {len(saved)} runs"
    if how == signal.SIGINT:
        assert proc.returncode == 130, f"want exit 130 got {proc.returncode}: {err}"
        assert "continue with --resume" in err
    done = _cli("campaign", str(camp), "--out", str(out), "--resume", "--workers", "2",
                "--no-report", cwd=tmp_path)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert _runs_in_parts(out) == list(range(runs)), "want every run exactly once"
    assert_same_rows(_rows(out), reference, "interrupted, then resumed")


#: Wall seconds a pool worker may outlive its campaign process (it looks every second).
WORKER_GONE_S = 30.0


def _running_children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` and that have not ended (zombies have)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(stat.parent.name))
    return out


def _still_running(pids: list[int]) -> list[int]:
    alive = []
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            alive.append(pid)
    return alive


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
@pytest.mark.parametrize("how", [signal.SIGTERM, signal.SIGKILL], ids=["kill", "kill-9"])
def test_a_campaign_killed_alone_leaves_no_worker_running(tmp_path: Path, how: int) -> None:
    """``kill PID`` (or a CI job's timeout) of the campaign alone, not of its process group."""
    camp, out = _campaign(tmp_path, INTERRUPTED_RUNS), tmp_path / "out"
    cmd = [sys.executable, "-m", "ground", "campaign", str(camp), "--out", str(out),
           "--workers", "2", "--no-report"]  # fmt: skip
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)  # fmt: skip
    workers: list[int] = []
    try:
        early = ""
        while not (line := proc.stderr.readline()).startswith("runs ") and line:
            early += line
        assert line, f"the campaign ended without a progress line: {early}"
        workers = _running_children(proc.pid)
        assert workers, "want the pool's worker processes running"
        proc.send_signal(how)
        _, err = proc.communicate(timeout=RUN_S)
        if how == signal.SIGTERM:
            assert proc.returncode == 130, f"want exit 130 got {proc.returncode}: {err}"
            assert "continue with --resume" in err, err
        deadline = time.monotonic() + WORKER_GONE_S
        while _still_running(workers) and time.monotonic() < deadline:
            time.sleep(0.2)
        left = _still_running(workers)
        assert not left, (f"want every worker gone within {WORKER_GONE_S:g} s of the campaign's "
                          f"end got {left} still running")  # fmt: skip
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        for pid in _still_running(workers):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        proc.wait()


def test_errors_are_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[campaign]\nname = 'x'\nruns = 1\nseed = 1\n")
    res = _cli("campaign", str(bad), cwd=tmp_path)
    assert res.returncode == 1
    assert res.stderr.strip() == (f"remus-ground: error: {bad}: campaign.scenario: want a "
                                  "non-empty string, got None")  # fmt: skip
    res = _cli("run", str(DATA / "short.toml"), "--replay", str(DATA / "small.toml"), "9",
               cwd=tmp_path)  # fmt: skip
    assert res.returncode == 1
    assert "--replay: run '9' is not a run of" in res.stderr
    assert res.stderr.count("\n") == 1


@pytest.mark.slow
@pytest.mark.integration
def test_a_replay_flies_the_run_alone_with_a_recording(
    tmp_path: Path, reference: list[dict[str, Any]]
) -> None:
    camp = _campaign(tmp_path, 4)
    row = reference[2]
    rec = tmp_path / "run2.rrd"
    res = _cli("run", str(tmp_path / "short.toml"), "--replay", str(camp), "2", "--record",
               str(rec), "--record-hz", "10", cwd=tmp_path)  # fmt: skip
    assert res.returncode == (0 if row["passed"] else 1), res.stdout + res.stderr
    assert f"campaign small run 2: seed {row['seed']}" in res.stdout
    assert f"recording: {rec}" in res.stdout
    assert rec.stat().st_size > 10_000
    t, _ = read_scalars(rec, "/control/depth_m")  # the replay's SITL got --record-hz 10
    spacing = float(np.median(np.diff(t)))
    assert abs(spacing - 0.1) < 1e-6, f"want rows 0.1 s apart (± 1e-6) got {spacing:.6f} s"
    for k in (1, 2):
        line = next(s for s in res.stdout.splitlines() if s.startswith(f"{k} "))
        value = row[f"check.{k}.value"]
        assert (
            f"{value:.3f} at t={row[f'check.{k}.t_s']:.2f} s" in line
            or not row[f"check.{k}.passed"]
        ), f"check {k}: want the campaign's {value:.3f} in {line!r}"


@pytest.mark.slow
def test_the_survey_campaign_flies_its_mission_in_workers_without_mavlink20_set(
    tmp_path: Path,
) -> None:
    """campaigns/survey-currents.toml: a mission file read in fresh worker processes.

    Workers import pymavlink before any link sets MAVLINK20, and mavwp reads a mission file
    through pymavlink's global dialect: every run once failed its upload with a TypeError.
    The scenario's --home is the campaign's vehicle home.
    """
    env = {k: v for k, v in _env().items() if k != "MAVLINK20"}
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "ground", "campaign", str(ROOT / "campaigns/survey-currents.toml"),
         "--out", str(out), "--limit", "2", "--workers", "2", "--no-report"],
        cwd=tmp_path, capture_output=True, text=True, timeout=RUN_S, env=env,
    )  # fmt: skip
    assert proc.returncode == 1, f"want exit 1 (runs left) got {proc.returncode}: {proc.stderr}"
    rows = _rows(out)
    assert [r["error"] for r in rows] == ["", ""], [r["traceback"] for r in rows]
    assert all(r["passed"] for r in rows), rows
    assert {r["check.4.value"] for r in rows} == {"COMPLETE"}, "want the text value kept"
