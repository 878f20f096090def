"""The sitl fixture from a test file outside the package (a separate pytest process)."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from tests.ground.test_cli import ROOT

pytestmark = [pytest.mark.integration, pytest.mark.slow]
PYTEST_BOUND_S = 600.0  # wall: a pytest process starting several SITLs on a slow machine

USER_TESTS = """
import time

import pytest
from ground import Above, Near, WaitTimeout


def test_dive(sitl):
    sitl.arm()
    sitl.set_mode("GUIDED")
    sitl.set_rpm(1500)
    sitl.set_depth(10)
    tel = sitl.wait_until(depth_m=Near(10, tol=0.2), timeout_s=120)
    assert tel.mode == "GUIDED"


def test_failure_message(sitl):
    with pytest.raises(WaitTimeout, match=r"want depth_m 50 \\(± 0.1\\) got .* at t=") :
        sitl.wait_until(depth_m=Near(50, tol=0.1), timeout_s=2)


@pytest.mark.sitl_args("--home", "41.524,-70.671,0,90")
def test_sitl_args_and_process(sitl, sitl_process):
    assert "--home" in sitl_process.command
    tel = sitl.wait_until(lambda t: t.lat_deg is not None, timeout_s=5)
    assert abs(tel.lat_deg - 41.524) < 1e-3


@pytest.mark.sitl_lockstep
def test_lockstep_marker(sitl):
    assert sitl.is_lockstep
    t0 = sitl.sim_time_s()
    time.sleep(0.3)  # wall time passes, simulated time does not
    assert sitl.sim_time_s() == t0
    sitl.arm()
    sitl.set_mode("GUIDED")
    sitl.set_rpm(1500)
    tel = sitl.wait_until(speed_m_s=Above(0.5), timeout_s=30)
    assert sitl.sim_time_s() <= tel.time_boot_s + 1.0  # at most one chunk past the sample


def test_lockstep_option(sitl, request):
    assert sitl.is_lockstep == request.config.getoption("sitl_lockstep")
"""


def test_fixture_from_an_outside_test_file(tmp_path):
    (tmp_path / "test_user.py").write_text(USER_TESTS)
    proc = subprocess.run(
        # No -p flag and no conftest: the installed package's pytest11 entry point
        # provides the fixture, exactly as for a user.
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
         "--sitl-record", str(tmp_path / "runs"), "test_user.py"],
        capture_output=True, text=True, timeout=PYTEST_BOUND_S, cwd=tmp_path,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert "5 passed" in proc.stdout
    recordings = sorted(p.name for p in (tmp_path / "runs").glob("*.rrd"))
    assert recordings == [
        "test_dive.rrd",
        "test_failure_message.rrd",
        "test_lockstep_marker.rrd",
        "test_lockstep_option.rrd",
        "test_sitl_args_and_process.rrd",
    ]
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--sitl-lockstep",
         "-k", "lockstep_option", "test_user.py"],
        capture_output=True, text=True, timeout=PYTEST_BOUND_S, cwd=tmp_path,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert "1 passed" in proc.stdout, "want --sitl-lockstep to put every fixture in lock-step"


def test_the_deterministic_test_in_the_docs_passes(tmp_path):
    doc = (ROOT / "docs" / "testing.md").read_text()
    found = re.search(r'```python\n("""A depth step flown in lock-step.*?)```', doc, re.S)
    assert found, "want the example of 'Writing a deterministic SITL test' in docs/testing.md"
    (tmp_path / "test_doc_example.py").write_text(found.group(1))
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-s", "-p", "no:cacheprovider",
         "test_doc_example.py"],
        capture_output=True, text=True, timeout=PYTEST_BOUND_S, cwd=tmp_path,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert "settled at t=" in proc.stdout, "want the example to say where it settled"
