"""The kernels compiled ahead of time give the same bits as numba's, and start without numba.

One build per test session (``python -m sitl.aot_build DIR``, as ``remus-sitl
--build-kernels`` runs it: ~10 s here with numba's cache warm) into a temporary
``REMUS_KERNEL_DIR``. Each side runs in its own interpreter: the same seeded random initial
states, setpoints and ocean, the kernels compiled ahead of time in one (numba never
imported) and numba's in the other (``REMUS_KERNELS=jit``); every step's state, the
navigation estimate and direct kernel calls on random states must agree to the bit.
"""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from sitl import aot
from tests.sitl.sitl_client import REPO

#: What building needs besides numba (docs/performance.md): a C compiler and setuptools.
_CC = any(shutil.which(c) for c in (os.environ.get("CC", "cc"), "gcc", "clang"))
_SETUPTOOLS = importlib.util.find_spec("setuptools") is not None

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        not (_CC and _SETUPTOOLS), reason="building needs a C compiler and setuptools"
    ),
]

#: Flights with random states and setpoints (seeded), hashed step by step, in each ocean.
FLIGHTS = textwrap.dedent("""
    import hashlib, json, sys
    from sitl import aot
    compiled = aot.activate()
    import numpy as np
    from sitl.core import simulation
    from sitl.plant import kernel
    rng = np.random.default_rng(np.random.SeedSequence(17))
    out = {"compiled": compiled}
    for env in (None, "coastal_survey"):
        for run in range(3):
            sim = simulation(environment=env, seed=run)
            s0 = sim.model.initial_state(depth_m=float(rng.uniform(2, 20)),
                                         u_m_s=float(rng.uniform(0.5, 2.0)))
            s0[9:12] += rng.uniform(-0.3, 0.3, 3)
            sim = simulation(environment=env, seed=run, initial_state=s0)
            sim.arm(); sim.set_mode("GUIDED")
            sim.set_rpm(float(rng.uniform(800, 1500))); sim.set_depth(float(rng.uniform(1, 30)))
            sim.set_heading(float(rng.uniform(-3, 3)))
            h = hashlib.sha256()
            for _ in range(150):
                sim.step(2)
                h.update(np.asarray(sim.state).tobytes())
            h.update(repr(sim.imu()).encode())
            if env:
                e = sim.estimate()
                h.update(repr((e.north, e.east, e.pos_sd_m)).encode())
            sim.disarm(); sim.step(50); h.update(np.asarray(sim.state).tobytes())
            out[f"{env}-{run}"] = h.hexdigest()
    m = sim.model
    h = hashlib.sha256()
    for _ in range(200):
        s = m.initial_state(depth_m=float(rng.uniform(0, 30)), u_m_s=float(rng.uniform(-1, 2.5)))
        s[:6] += rng.normal(0, 0.2, 6); s[9:12] += rng.uniform(-0.5, 0.5, 3)
        new = np.empty(s.size)
        r = kernel.rk4_kernel(s, *rng.uniform(-0.3, 0.3, 2), float(rng.uniform(0, 1500)),
                              m.coeffs, rng.normal(0, 0.5, 3), 0.01, new)
        h.update(np.float64(r).tobytes()); h.update(new.tobytes())
        h.update(np.float64(kernel.submerged_fraction(float(rng.uniform(-1, 1)), 0.1)).tobytes())
    from sitl.mavlink import state_telemetry as tm
    from sitl.mavlink import status_values as su

    def _status(rng):  # whole numbers where the kernel takes an int, NaN where absent
        u = rng.integers(0, 3, su.N_STATUS).astype(float)
        u[su.U_MODE] = rng.choice([3, 4, 19])
        opt = rng.uniform(-3, 30, su.U_T_RPM - su.U_T_DEPTH)
        u[su.U_T_DEPTH:su.U_T_RPM] = np.where(rng.random(opt.size) < 0.3, np.nan, opt)
        u[su.U_B_V:su.U_B_LEFT_S + 1] = rng.uniform(0, 60, 6)
        u[su.U_RC:] = rng.integers(900, 2100, su.RC_CHANNELS)
        return u

    framer = tm.StateFramer()
    for i in range(200):
        s = m.initial_state(depth_m=float(rng.uniform(-1, 300)), u_m_s=float(rng.uniform(-2, 3)))
        s[:12] += rng.normal(0, 2.0, 12)
        s[14] = rng.uniform(-1600, 1600)
        tb = int(rng.integers(0, 2**32))
        x = s + rng.normal(0, 0.01, 15)  # an estimate beside the truth
        args = (x, s, tb, tb * 1000 + 1_700_000_000_000_000, *rng.uniform(-0.4, 0.4, 2),
                float(rng.uniform(-1600, 1600)), float(rng.uniform(-50, 50)), 0.3,
                float(rng.uniform(1000, 2000)), 10055.0, 9.81, 0.5, float(rng.uniform(-80, 80)),
                float(rng.uniform(-180, 180)), *rng.normal(0, 1, 2),
                rng.choice(np.array([0, 19, 21, 33, 70]), 8), m.coeffs, _status(rng))
        h.update(framer.frames(int(rng.integers(0, tm.ALL + 1)), args, i % 256, 1, 1))
    out["kernels"] = h.hexdigest()
    out["numba"] = "numba" in sys.modules
    print(json.dumps(out))
""")


@pytest.fixture(scope="session")
def kernel_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("kernels")
    _build(root)
    assert aot.module_path(root).is_file(), f"want the module at {aot.module_path(root)}"
    return root


def _build(root: Path, *, cli: bool = False) -> str:
    """The build's output line (it must succeed): ``python -m sitl.aot_build root``, or with
    ``cli`` ``python -m sitl --build-kernels`` with ``REMUS_KERNEL_DIR=root``."""
    args = ["sitl", "--build-kernels"] if cli else ["sitl.aot_build", str(root)]
    env = dict(os.environ, PYTHONPATH=str(REPO), REMUS_KERNEL_DIR=str(root))
    out = subprocess.run([sys.executable, "-m", *args], cwd=REPO, env=env, capture_output=True,
                         text=True, timeout=900)  # fmt: skip
    assert out.returncode == 0, f"want the build to succeed got {out.stderr}"
    return out.stdout.strip()


def _run(code: str, **env: str) -> dict[str, object]:
    full = dict(os.environ, PYTHONPATH=str(REPO), **env)
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=full, capture_output=True,
                         text=True, timeout=600)  # fmt: skip
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.splitlines()[-1])  # type: ignore[no-any-return]


def test_compiled_kernels_same_bits_as_numba_s(kernel_dir):
    compiled = _run(FLIGHTS, REMUS_KERNEL_DIR=str(kernel_dir))
    jitted = _run(FLIGHTS, REMUS_KERNEL_DIR=str(kernel_dir), REMUS_KERNELS="jit")
    assert compiled.pop("compiled") is True, "want the compiled kernels loaded"
    assert compiled.pop("numba") is False, "want numba never imported with compiled kernels"
    assert jitted.pop("compiled") is False, "want numba's kernels with REMUS_KERNELS=jit"
    assert jitted.pop("numba") is True
    differ = [k for k in jitted if compiled[k] != jitted[k]]
    assert not differ, f"want the same bits compiled and numba got different {differ}"


def test_sitl_ready_before_its_first_heartbeat_and_flies_without_numba(kernel_dir, tmp_path):
    script = tmp_path / "fly.json"  # arm, GUIDED (4): the autopilot runs every step
    script.write_text(json.dumps([
        {"t": 0.2, "type": "COMMAND_LONG", "command": 400, "param1": 1},
        {"t": 0.3, "type": "COMMAND_LONG", "command": 176, "param1": 1, "param2": 4},
    ]))  # fmt: skip
    code = textwrap.dedent(f"""
        import json, sys
        from sitl import aot
        ok = aot.activate()
        from sitl.app import build
        from sitl.cli import build_parser
        from sitl.stopping import StopFlag
        from sitl.loop import run
        app = build(build_parser().parse_args([
            "--no-record", "--no-params", "--speedup", "max", "--duration", "20", "--script",
            {str(script)!r}, "--out", "udpout:127.0.0.1:9"]))
        app.vehicle.warm_up()
        ready = "numba" in sys.modules
        run(app.vehicle, stop=StopFlag(), duration_steps=app.duration_steps)
        out = {{"ok": ok, "status": aot.status, "ready": ready, "numba": "numba" in sys.modules,
               "armed": app.vehicle.sim.logic.armed, "t": app.vehicle.t}}
        app.vehicle.close()
        print(json.dumps(out))
    """)
    got = _run(code, REMUS_KERNEL_DIR=str(kernel_dir))
    assert got["ok"], f"want the compiled kernels loaded got {got}"
    assert "compiled ahead of time" in str(got["status"]), f"got {got}"
    assert got["ready"] is False, "want the vehicle built and warm without numba"
    assert got["armed"] is True, f"want the script to have armed it got {got}"
    assert got["numba"] is False, (
        f"want 20 s of default telemetry, armed in GUIDED, without numba got {got}"
    )


def test_remus_sitl_build_kernels_replaces_the_module_in_place(kernel_dir):
    before = aot.module_path(kernel_dir).stat().st_ino
    said = _build(kernel_dir, cli=True)
    after = aot.module_path(kernel_dir)
    assert said == f"kernels compiled ahead of time: {after}", f"got {said!r}"
    assert after.stat().st_ino != before, "want a new file moved over the old one"
    assert [p.name for p in after.parent.iterdir()] == [after.name], "want no temporary left"
