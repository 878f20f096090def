"""Finding the compiled kernels: absent, stale, broken or refused, the SITL runs on numba."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

from sitl import aot
from tests.sitl.sitl_client import REPO

#: Activate, build the vehicle, step it; print what was used.
START = textwrap.dedent("""
    import json, sys
    from sitl import aot
    ok = aot.activate()
    from sitl.core import simulation
    sim = simulation()
    sim.arm(); sim.set_mode("GUIDED"); sim.set_rpm(1500); sim.step(500)
    print(json.dumps({"ok": ok, "status": aot.status, "numba": "numba" in sys.modules,
                      "u": float(sim.state[0])}))
""")


def _start(**env: str) -> dict[str, object]:
    full = dict(os.environ, PYTHONPATH=str(REPO), **env)
    out = subprocess.run([sys.executable, "-c", START], cwd=REPO, env=full, capture_output=True,
                         text=True, timeout=600)  # fmt: skip
    assert out.returncode == 0, out.stderr
    got: dict[str, object] = json.loads(out.stdout.splitlines()[-1])
    assert got["numba"] is True, f"want numba loaded got {got}"
    assert float(got["u"]) > 0.05, f"want under way (u > 0.05 m/s) after 5 s got {got}"  # type: ignore[arg-type]
    return got


def test_absent_module_runs_on_numba_with_a_hint(tmp_path):
    got = _start(REMUS_KERNEL_DIR=str(tmp_path))
    assert got["ok"] is False, f"got {got}"
    assert "--build-kernels" in str(got["status"]), f"want the hint got {got}"


def test_module_of_other_sources_is_not_used(tmp_path):
    stale = tmp_path / "0123456789abcdef01234567" / aot.module_path(tmp_path).name
    stale.parent.mkdir()
    stale.write_bytes(b"built from other sources")
    got = _start(REMUS_KERNEL_DIR=str(tmp_path))
    assert got["ok"] is False, f"got {got}"
    assert "--build-kernels" in str(got["status"]), f"want the hint got {got}"


def test_broken_module_runs_on_numba_and_says_why(tmp_path):
    path = aot.module_path(tmp_path)
    path.parent.mkdir(parents=True)
    path.write_bytes(b"\x7fELF not really")
    got = _start(REMUS_KERNEL_DIR=str(tmp_path))
    assert got["ok"] is False, f"got {got}"
    assert "did not load" in str(got["status"]), f"want the reason got {got}"


def test_remus_kernels_jit_refuses_the_module(tmp_path):
    got = _start(REMUS_KERNEL_DIR=str(tmp_path), REMUS_KERNELS="jit")
    assert got["ok"] is False, f"got {got}"
    assert "REMUS_KERNELS=jit" in str(got["status"]), f"want the reason got {got}"


def test_key_names_sources_and_cache_root_follows_env(tmp_path, monkeypatch):
    monkeypatch.setenv("REMUS_KERNEL_DIR", str(tmp_path))
    assert aot.cache_root() == tmp_path
    assert aot.module_path().parent == tmp_path / aot.key()
    monkeypatch.delenv("REMUS_KERNEL_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert aot.cache_root() == tmp_path / "xdg" / "remus-sitl" / "kernels"
    assert len(aot.key()) == 24, f"want 24 hex digits got {aot.key()!r}"
    assert aot.key() == aot.key(), "want a stable key"


def _fake_build(root, name, mtime):
    d = root / name
    d.mkdir()
    (d / f"{aot.MODULE}.cpython-311-x86_64-linux-gnu.so").write_bytes(b"\0")
    os.utime(d, (mtime, mtime))
    return d


def test_prune_keeps_the_newest_builds_and_this_one(tmp_path):
    builds = [_fake_build(tmp_path, f"{i:024x}", 1000.0 + i) for i in range(6)]
    other = tmp_path / "notes"  # not a build: left alone
    other.mkdir()
    short = _fake_build(tmp_path, "abc", 1.0)  # a name that is no key: left alone
    gone = aot.prune(tmp_path, keep=builds[0].name, count=3)
    left = sorted(p.name for p in tmp_path.iterdir())
    want = sorted([builds[0].name, builds[5].name, builds[4].name, "notes", short.name])
    assert left == want, f"want {want} left got {left}"
    assert sorted(gone) == sorted(builds[1:4]), f"want the 3 oldest others deleted got {gone}"
    assert aot.prune(tmp_path / "absent", keep="x") == [], "want nothing done without a root"
