"""The Python examples in README.md and docs/ run as written.

Each file's examples run in order in one namespace, as a reader pastes them into one session
(a later example may use what an earlier one defined). An example that listens for
remus-sitl at 127.0.0.1:14550 (MAVSDK's: 14540) runs against a SITL started for it on a free
loopback port (``SITL_ARGS``: as its text starts it, or faster where it waits in simulated
time); a
``test_*(sitl)`` function it defines is called with a freshly spawned vehicle, as the pytest
fixture would. An example not run says why in ``NOT_RUN``; its imports still run, for the
examples after it. A new example is run, or fails here until it is classified. Every option
a command line in the docs names must exist.
"""

from __future__ import annotations

import argparse
import ast
import contextlib
import os
import re
import socket
import subprocess
import textwrap
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from ground.spawn import sitl_command, spawn_sitl

ROOT = Path(__file__).resolve().parents[1]
FILES = ["README.md", *sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "docs").glob("*.md"))]
BLOCK = re.compile(r"^( *)```python\n(.*?)^\1```", re.S | re.M)
#: Where an example listens for remus-sitl: its default outputs (ground: 14550, MAVSDK: 14540).
DEFAULT_URL = re.compile(r"(udpin:(?://)?127\.0\.0\.1:)(?:14550|14540)\b")
#: Examples run against a SITL: (file, how its code starts) -> remus-sitl options.
SITL_ARGS: dict[tuple[str, str], tuple[str, ...]] = {
    ("README.md", "from ground import Near, Vehicle"): ("--speedup", "50"),
    ("docs/ground.md", "from ground import Below, Vehicle"): ("--speedup", "50"),
    ("docs/ground.md", 'with Vehicle.connect("udpin:127.0.0.1:14550") as sub:  # remus-sitl '
                       "--paused --speedup max"): ("--paused", "--speedup", "max"),
    ("docs/reliability.md", "import hashlib"): ("--signing-key", "my passphrase"),
    ("docs/interop.md", "import json"): ("--speedup", "1"),  # MAVSDK, in wall time
}  # fmt: skip
#: Examples not run: (file, how its code starts) -> why.
NOT_RUN: dict[tuple[str, str], str] = {
    ("docs/campaigns.md", "import pandas as pd"): "reads a campaign's results directory",
    ("docs/gym.md", "import gymnasium, sitl.gym"): "run by tests/sitl/gym/test_baselines.py",
    ("docs/recordings.md", "# a flat seafloor at 25 m"): "calls on a recorder the text describes",
    ("docs/testing.md", '"""A depth step'): "run by tests/ground/test_pytest_plugin.py",
}  # fmt: skip
#: Wall-clock bound of a SITL example's spawn (a first run compiles its kernels).
SPAWN_S = 300.0


@dataclass(frozen=True)
class Example:
    """One ```python block: where it is and its code (dedented)."""

    path: str
    line: int
    code: str

    def entry(self, table: dict[tuple[str, str], Any]) -> tuple[str, str] | None:
        """Its key in one of the tables above (file, how its code starts), or None."""
        found = [k for k in table if k[0] == self.path and self.code.startswith(k[1])]
        assert len(found) <= 1, f"{self.name}: two entries name it: {found}"
        return found[0] if found else None

    @property
    def name(self) -> str:
        """``docs/ground.md:9``: the compiled code's file name, in a traceback."""
        return f"{self.path}:{self.line}"


def examples(path: str) -> list[Example]:
    """The ```python blocks of one file, in order."""
    text = (ROOT / path).read_text(encoding="utf-8")
    return [Example(path, text.count("\n", 0, m.start()) + 2, textwrap.dedent(m.group(2)))
            for m in BLOCK.finditer(text)]  # fmt: skip


def _imports(code: str) -> str:
    """Only the top-level imports of ``code``."""
    tree = ast.parse(code)
    tree.body = [n for n in tree.body if isinstance(n, ast.Import | ast.ImportFrom)]
    return ast.unparse(tree)


@contextmanager
def _sitl_for(ex: Example, args: tuple[str, ...]) -> Iterator[str]:
    """The example's code with its SITL's address: a SITL sending there, stopped after."""
    assert DEFAULT_URL.search(ex.code), f"{ex.name}: want it to connect to {DEFAULT_URL.pattern}"
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        s.settimeout(SPAWN_S)
        port = s.getsockname()[1]
        cmd = sitl_command(port, extra_args=args)
        proc = subprocess.Popen([*cmd, "--lifeline"], stdin=subprocess.PIPE, text=True,
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                env=dict(os.environ, PYTHONPATH=str(ROOT)))  # fmt: skip
        try:
            s.recv(65535)  # its first HEARTBEAT: kernels compiled, the example's wait is short
        except TimeoutError:
            proc.kill()
            raise AssertionError(f"{ex.name}: no HEARTBEAT from the SITL in {SPAWN_S} s") from None
    try:
        yield DEFAULT_URL.sub(rf"\g<1>{port}", ex.code)
    finally:
        proc.terminate()
        _, err = proc.communicate(timeout=30)
        assert proc.returncode == 0, f"{ex.name}: the SITL exited {proc.returncode}: {err[-2000:]}"


def _run_tests(ex: Example, ns: dict[str, Any], before: set[str]) -> None:
    """Call each ``test_*(sitl)`` the example defined with a fresh SITL's vehicle."""
    for name in sorted(set(ns) - before):
        if name.startswith("test_") and callable(ns[name]):
            sim = spawn_sitl(connect_timeout_s=SPAWN_S)
            try:
                ns[name](sim.vehicle)
            finally:
                sim.stop()


@pytest.mark.parametrize("path", [p for p in FILES if examples(p)])
def test_the_examples_run_as_written(path: str) -> None:
    ns: dict[str, Any] = {"__name__": "__doc_example__"}
    try:
        _run_examples(path, ns)
    finally:
        ns.clear()  # what they made goes now (MAVSDK's instance aborts at interpreter exit)


def _run_examples(path: str, ns: dict[str, Any]) -> None:
    for ex in examples(path):
        if ex.entry(NOT_RUN):
            with contextlib.suppress(ModuleNotFoundError):  # e.g. pandas, not a dependency
                exec(compile(_imports(ex.code), ex.name, "exec"), ns)
            continue
        before = set(ns)
        if key := ex.entry(SITL_ARGS):
            with _sitl_for(ex, SITL_ARGS[key]) as code:
                exec(compile(code, ex.name, "exec"), ns)
        else:
            assert not DEFAULT_URL.search(ex.code), f"{ex.name}: connects to a SITL: see SITL_ARGS"
            exec(compile(ex.code, ex.name, "exec"), ns)
        _run_tests(ex, ns, before)


def test_every_table_entry_names_an_example() -> None:
    named = {ex.entry(t) for p in FILES for ex in examples(p) for t in (SITL_ARGS, NOT_RUN)}
    stale = sorted((set(SITL_ARGS) | set(NOT_RUN)) - named)
    assert not stale, f"want every entry to name an example's first line got stale {stale}"


def _options(parser: argparse.ArgumentParser) -> set[str]:
    """Every option string of a parser and its subcommands'."""
    out: set[str] = set()
    for action in parser._actions:
        out.update(action.option_strings)
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                out |= _options(sub)
    return out


#: A command line in the text: the program, then what follows it up to the line's end, a
#: backquote, a table bar, a comment or a closing parenthesis.
COMMAND = re.compile(r"(remus-sitl|python -m sitl|remus-ground)((?: +[^`|;#)\n]*)?)")

OPTION = re.compile(r"(?<![\w-])(--[a-z][a-z0-9-]*)")


def unknown_options(text: str) -> list[str]:
    """``line N: PROGRAM --option`` for each option a command line names that it lacks."""
    from ground.cli import build_parser as ground_parser
    from sitl.cli import build_parser as sitl_parser

    sitl_opts, ground_opts = _options(sitl_parser()), _options(ground_parser())
    found = []
    for n, line in enumerate(text.splitlines(), 1):
        for m in COMMAND.finditer(line):
            known = ground_opts if m.group(1) == "remus-ground" else sitl_opts
            named = OPTION.findall(m.group(2))
            found += [f"line {n}: {m.group(1)} {opt}" for opt in named if opt not in known]
    return found


def test_every_option_a_command_line_in_the_docs_names_exists() -> None:
    assert unknown_options("run `remus-sitl --speedup 10 --bogus` | `remus-ground run --nope`") == [
        "line 1: remus-sitl --bogus", "line 1: remus-ground --nope"
    ]  # fmt: skip
    texts = [*FILES, *(p.relative_to(ROOT).as_posix() for p in ROOT.glob("scenarios/*.toml"))]
    stale = {p: u for p in texts if (u := unknown_options((ROOT / p).read_text("utf-8")))}
    assert not stale, f"want only options the programs have got {stale}"
