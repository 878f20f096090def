"""ground/params.py and the Vehicle's parameter and lock-step methods, against a real SITL."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

from ground.errors import CommandDenied

pytestmark = [pytest.mark.integration, pytest.mark.timeout(120)]

GAIN = "NDI_DEP_K1"  # depth loop K1 (1/s), range 0..10
CLI_BOUND_S = 300  # wall: one CLI process (start-up, connect, answer) on a slow machine


def test_set_param_confirms_and_changes_the_gain(sitl):
    before = sitl.get_param(GAIN)
    assert math.isclose(sitl.set_param(GAIN, before * 0.8), before * 0.8, rel_tol=1e-6)
    assert math.isclose(sitl.get_param(GAIN), before * 0.8, rel_tol=1e-6)


def test_refused_set_raises_with_the_vehicle_reason(sitl):
    with pytest.raises(CommandDenied, match=rf"param {GAIN} = 1e\+06 refused") as info:
        sitl.set_param(GAIN, 1e6)
    assert info.value.reason, "want the SITL's STATUSTEXT reason"
    with pytest.raises(ValueError, match="finite"):
        sitl.set_param(GAIN, math.nan)


def test_pause_and_step_advance_exactly(sitl):
    sitl.pause()
    t0 = sitl.sim_time_s()
    t_paused = sitl.sim_time_s()
    assert t_paused == t0, f"want time stopped at t={t0:.2f} s got t={t_paused:.2f} s"
    t1 = sitl.step(150)
    assert abs(t1 - (t0 + 1.5)) < 1e-6, f"want t={t0 + 1.5:.2f} s got t={t1:.3f} s"
    assert sitl.sim_time_s() == t1, "want time stopped again after the steps"
    sitl.resume()
    sitl.sleep(1.0)


def test_cli_param_get_and_set(sitl_process):
    url = f"udpin:127.0.0.1:{sitl_process.vehicle.local_port}"
    sitl_process.vehicle.close()  # free the port for the CLI
    run = [sys.executable, "-m", "ground", "--url", url, "--timeout", "10", "param"]
    opts = {"capture_output": True, "text": True, "timeout": CLI_BOUND_S}
    out = subprocess.run([*run, "set", GAIN, "0.5"], **opts)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == f"{GAIN} = 0.5"
    got = subprocess.run([*run, "get", GAIN], **opts)
    assert got.stdout.strip() == f"{GAIN} = 0.5", got.stderr
    bad = subprocess.run([*run, "set", GAIN, "99"], **opts)
    assert bad.returncode == 1
    assert bad.stderr.count("\n") == 1, f"want one error line got {bad.stderr!r}"
