"""The house rules a machine can check: ruff lint and format, mypy --strict on every package."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: style.md: strict typing, of the pure core from day one and now of every package.
STRICT = ["autopilot", "sitl", "ground"]


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=240)


def _tool(name: str) -> str:
    exe = Path(sys.executable).with_name(name)
    found = str(exe) if exe.exists() else shutil.which(name)
    if found is None:
        pytest.skip(f"{name} is not installed (pip install '.[test]')")
    return found


def test_ruff_check_is_clean() -> None:
    res = _run(_tool("ruff"), "check", ".")
    assert res.returncode == 0, f"want ruff clean got:\n{res.stdout[-3000:]}"


def test_ruff_format_is_clean() -> None:
    res = _run(_tool("ruff"), "format", "--check", ".")
    assert res.returncode == 0, f"want formatted got:\n{res.stdout[-3000:]}"


def test_mypy_strict_on_every_package() -> None:
    # Untyped third-party modules (pymavlink, rerun's internals) are followed silently.
    res = _run(_tool("mypy"), "--strict", "--ignore-missing-imports", "--follow-imports=silent",
               *STRICT)  # fmt: skip
    assert res.returncode == 0, f"want mypy --strict clean got:\n{res.stdout[-3000:]}"
