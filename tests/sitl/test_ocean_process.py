"""The real process in an ocean (``--environment``, ``--seed``): start-up errors, determinism.

Same seed and file: bit-identical telemetry at ``--speedup 1``, ``10`` and ``max`` (simulated
time windows, compared message by message); another seed: other noise.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import pytest

from tests.sitl.sitl_client import startup_error, vehicle

pytestmark = pytest.mark.integration

#: The messages compared: the estimate, the sensors' health, GPS, the DVL altitude, NavErr.
KINDS = ("ATTITUDE", "LOCAL_POSITION_NED", "GPS_RAW_INT", "EKF_STATUS_REPORT", "RAW_IMU",
         "SCALED_PRESSURE2", "NAMED_VALUE_FLOAT")  # fmt: skip
DURATION_S = 4.0
WALL_LIMIT_S = 60.0  # generous: a loaded machine; the run ends by its --duration
SCRIPT = [
    {"t": 0.5, "type": "COMMAND_LONG", "command": 400, "param1": 1},
    {"t": 0.5, "type": "COMMAND_LONG", "command": 176, "param1": 1, "param2": 4},
    {"t": 0.6, "type": "COMMAND_LONG", "command": 178, "param1": 1, "param2": -1, "param3": 25},
    {"t": 0.7, "type": "SET_POSITION_TARGET_GLOBAL_INT", "coordinate_frame": 6,
     "type_mask": 3579, "alt": -3.0},
]  # fmt: skip


def _telemetry(script: Path, speedup: str, seed: int) -> dict[tuple[str, int, str], Any]:
    args = ("--script", str(script), "--duration", str(DURATION_S),
            "--environment", "coastal_survey", "--seed", str(seed))  # fmt: skip
    out: dict[tuple[str, int, str], Any] = {}
    with vehicle(*args, speedup=speedup) as v:
        v.heartbeat()
        end = time.monotonic() + WALL_LIMIT_S
        while time.monotonic() < end:  # until the run is over and its datagrams are read
            m = v.recv(0.2)
            if m is None and v.proc.poll() is not None:
                break
            if m is None or m.get_type() not in KINDS or getattr(m, "name", "") == "RTF":
                continue  # RTF is the wall clock's
            d = m.to_dict()
            t = d.pop("time_boot_ms", None)
            t = d.pop("time_usec", 0) // 1000 if t is None else t
            out[(m.get_type(), t, str(d.pop("name", "")))] = d
        assert v.proc.wait(5) == 0
    return out


@pytest.mark.slow
def test_same_seed_same_telemetry_at_any_speedup_and_another_seed_differs(tmp_path: Path):
    script = tmp_path / "dive.json"
    script.write_text(json.dumps(SCRIPT))
    runs = {s: _telemetry(script, s, seed=7) for s in ("1", "10", "max")}
    ref = runs["1"]
    assert len(ref) > 50, f"want the streams received got {len(ref)} messages"
    for speed, got in runs.items():
        common = set(ref) & set(got)
        assert len(common) >= 0.7 * len(ref), f"speedup {speed}: only {len(common)} in common"
        moved = sorted(k for k in common if ref[k] != got[k])
        assert not moved, f"speedup {speed}: want bit-identical, differs at {moved[:3]}"
    other = _telemetry(script, "max", seed=8)
    common = [k for k in set(ref) & set(other) if k[0] == "NAMED_VALUE_FLOAT" and k[2] == "NavErr"]
    assert common, "want NavErr in both runs"
    same = [k for k in common if ref[k] == other[k]]
    assert not same, f"want other noise with another seed, NavErr equal at {sorted(same)[:3]}"


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("nosuch", "unknown environment 'nosuch': no such file, and not a shipped one"),
        ("bad.toml", "bad.toml: unknown key 'current.speed'"),
    ],
)
def test_a_bad_environment_is_one_line_at_start(tmp_path: Path, spec: str, message: str):
    (tmp_path / "bad.toml").write_text("[current]\nspeed = 0.2\n")
    last = startup_error("--no-params", "--environment", spec, cwd=tmp_path)
    assert message in last, f"want {message!r} got {last!r}"
