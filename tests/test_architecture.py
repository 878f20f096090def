"""The import rules of the house, enforced by an ast walk over every import statement.

Every ``import`` counts, at module level, inside functions and under ``TYPE_CHECKING``:

* autopilot/ is pure: no sitl, ground, sockets, clocks, threads, pymavlink or rerun.
* sitl/plant/ is pure physics: of the autopilot only its state layout (``autopilot.state``,
  the one definition of the state vector) and its angle wrap (``autopilot.angles``, compiled
  with ``autopilot.jit``), no I/O.
* sitl/plant/ is pure physics: nothing of the autopilot but its state layout
  (``autopilot.state``, the one definition of the state vector), no I/O.
* sitl/core/ and sitl/vehicle/ (the simulation without MAVLink) import no pymavlink, no rerun,
  no sockets or clocks, and nothing of sitl's MAVLink, loop or command-line layers.
* Within sitl/, only sitl/mavlink/ imports pymavlink, only sitl/recording/ imports rerun, only
  sitl/loop.py sleeps and only sitl/mavlink/endpoints.py opens sockets.
* ground/ is a thin client: it never imports the simulator's packages, except
  ground/campaign/, whose headless runs are the simulator: it may import the core, the
  ocean, the plant, the distributions (sitl.dispersions, shared with sitl/gym/),
  remus-sitl's MAVLink vehicle and the autopilot, and its host.py (a
  campaign run as a SITL process) also remus-sitl's loop, options, recorder and start-up
  errors. Of the rest of ground/ only the command line (cli.py) imports ground.campaign.
* No import cycles among the modules of sitl/, autopilot/ and ground/.
* sitl/ocean/ (the ocean models) is MAVLink-free and pure: of the simulator it imports only
  itself and the plant (and the autopilot's state layout), so the core can wrap it.
* sitl/gym/ (the Gymnasium environments) sits on the core: of the simulator it imports the
  core, the ocean and the plant (and the autopilot), no MAVLink, rerun, sockets, clocks or
  ground client; importing sitl.core does not load gymnasium.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("autopilot", "sitl", "ground")
_IO = {"socket", "time", "threading", "select", "pymavlink", "rerun"}

#: package folder -> imported names (top-level modules or dotted prefixes) it must not use.
FORBIDDEN = {
    "autopilot": {"sitl", "ground", *_IO},
    "sitl/plant": {"autopilot", "ground", *_IO},
    "sitl/core": {"ground", "sitl.mavlink", "sitl.loop", "sitl.app", "sitl.cli", *_IO},
    "sitl/vehicle": {
        "ground",
        "sitl.mavlink",
        "sitl.loop",
        "sitl.app",
        "sitl.cli",
        "sitl.core",
        *_IO,
    },
    "sitl/ocean": {
        "autopilot",
        "ground",
        "sitl.core",
        "sitl.vehicle",
        "sitl.mavlink",
        "sitl.recording",
        "sitl.loop",
        "sitl.app",
        "sitl.cli",
        "sitl.geo",
        *_IO,
    },
    "ground": {"sitl", "autopilot"},
    # The learning environments sit on the core: no MAVLink, rerun, sockets or clocks, and
    # no client (a policy flies on the MAVLink vehicle through one it is handed). Of the
    # simulator they use the core, the ocean and the plant (the core re-exports what they
    # need of the vehicle logic and the home).
    "sitl/gym": {
        "ground",
        "sitl.vehicle",
        "sitl.geo",
        "sitl.mavlink",
        "sitl.recording",
        "sitl.loop",
        "sitl.app",
        "sitl.cli",
        *_IO,
    },
}
#: Exceptions to a forbidden package: the one state layout, the one angle wrap (and the
#: module it is compiled with).
_SHARED = {"autopilot.state", "autopilot.angles", "autopilot.jit"}
ALLOWED = {"sitl/plant": _SHARED, "sitl/ocean": _SHARED}
#: Folders inside a checked folder that have rules of their own.
SEPARATE = {"ground": ("ground/campaign",)}
#: ground/campaign/: the simulator a headless run needs (no sockets, loop, recorder, CLI).
CAMPAIGN_ENGINE = {
    "sitl.core", "sitl.ocean", "sitl.plant", "sitl.mavlink", "sitl.dispersions", "autopilot",
}  # fmt: skip
#: ground/campaign/host.py is a SITL process: remus-sitl's loop, options, recorder, version,
#: what stops it.
CAMPAIGN_HOST = CAMPAIGN_ENGINE | {
    "sitl.__version__", "sitl.loop", "sitl.cli", "sitl.pacing", "sitl.recording", "sitl.errors",
    "sitl.vehicle.failsafe", "sitl.stopping",
}  # fmt: skip


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imported(path: Path) -> Iterator[str]:
    """Every name an import statement of the file imports, dotted (absolute and relative).

    ``from a.b import c`` gives ``a.b.c``: the module ``a.b.c`` if there is one, else the
    name ``c`` of module ``a.b`` (``_graph`` resolves a name to its longest module prefix).
    """
    tree = ast.parse(path.read_text(), filename=str(path))
    package = _module_name(path).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package[: len(package) - node.level + 1]
                base = ".".join([*up, base] if base else up)
            yield from (f"{base}.{alias.name}" for alias in node.names)


def _files(folder: str) -> list[Path]:
    return sorted((ROOT / folder).rglob("*.py"))


def _matches(name: str, rule: str) -> bool:
    return name == rule or name.startswith(rule + ".")


@pytest.mark.parametrize("folder", sorted(FORBIDDEN))
def test_forbidden_imports(folder: str) -> None:
    skip = tuple(ROOT / s for s in SEPARATE.get(folder, ()))
    files = [f for f in _files(folder) if not any(f.is_relative_to(s) for s in skip)]
    assert files, f"no Python files under {folder}/"
    allowed = ALLOWED.get(folder, set())
    bad: dict[str, list[str]] = {}
    for f in files:
        for name in set(_imported(f)):
            if any(_matches(name, a) for a in allowed):
                continue
            hits = [r for r in FORBIDDEN[folder] if _matches(name, r)]
            if hits:
                bad.setdefault(str(f.relative_to(ROOT)), []).append(name)
    assert not bad, f"{folder}/ must not import these: {bad}"


def test_campaigns_import_only_the_engine_of_the_simulator() -> None:
    files = _files("ground/campaign")
    assert files, "no Python files under ground/campaign/"
    bad: dict[str, list[str]] = {}
    for f in files:
        allowed = CAMPAIGN_HOST if f.name == "host.py" else CAMPAIGN_ENGINE
        for name in set(_imported(f)):
            simulator = _matches(name, "sitl") or _matches(name, "autopilot")
            if simulator and not any(_matches(name, a) for a in allowed):
                bad.setdefault(str(f.relative_to(ROOT)), []).append(name)
    assert not bad, f"ground/campaign/ may import only {sorted(CAMPAIGN_ENGINE)}: {bad}"


def test_only_the_command_line_of_ground_imports_campaigns() -> None:
    users = {u for u in _users("ground", "ground.campaign") if not u.startswith("ground/campaign/")}
    assert users <= {"ground/cli.py"}, f"client modules importing ground.campaign: {users}"


def _users(folder: str, module: str) -> set[str]:
    return {
        str(f.relative_to(ROOT))
        for f in _files(folder)
        if any(_matches(name, module) for name in _imported(f))
    }


def test_only_the_mavlink_package_imports_pymavlink_in_sitl() -> None:
    users = _users("sitl", "pymavlink")
    outside = {u for u in users if not u.startswith("sitl/mavlink/")}
    assert users, "sitl/mavlink should import pymavlink"
    assert not outside, f"pymavlink imported outside sitl/mavlink: {outside}"


def test_only_the_recording_sink_imports_rerun_in_sitl() -> None:
    users = _users("sitl", "rerun")
    outside = {u for u in users if not u.startswith("sitl/recording/")}
    assert users, "the recording sink should import rerun"
    assert not outside, f"rerun imported outside sitl/recording: {outside}"


def _calls_sleep(path: Path) -> bool:
    tree = ast.parse(path.read_text(), filename=str(path))
    return any(isinstance(node, ast.Attribute) and node.attr == "sleep" for node in ast.walk(tree))


def test_only_the_loop_sleeps_and_only_endpoints_open_sockets() -> None:
    sleepers = {str(f.relative_to(ROOT)) for f in _files("sitl") if _calls_sleep(f)}
    assert sleepers <= {"sitl/loop.py"}, f"only sitl/loop.py may sleep, also: {sleepers}"
    sockets = _users("sitl", "socket")
    assert sockets <= {"sitl/mavlink/endpoints.py"}, f"sockets outside endpoints.py: {sockets}"


def _graph() -> dict[str, set[str]]:
    """Module -> the project modules it imports (a name resolves to the longest module)."""
    files = [f for p in PACKAGES for f in _files(p)]
    modules = {_module_name(f): f for f in files}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        targets = set()
        for imported in _imported(path):
            parts = imported.split(".")
            for n in range(len(parts), 0, -1):
                candidate = ".".join(parts[:n])
                if candidate in modules:
                    if candidate != name:
                        targets.add(candidate)
                    break
        graph[name] = targets
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles() -> None:
    graph = _graph()
    assert len(graph) > 50, f"want every module in the graph, got {len(graph)}"
    cycles = _cycles(graph)
    assert not cycles, f"import cycles (each list imports itself round): {cycles}"


def test_the_cycle_finder_finds_a_cycle() -> None:
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def _fresh_python(code: str) -> str:
    """What ``code`` prints in a new interpreter (nothing imported yet), stripped."""
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, check=True)  # fmt: skip
    return out.stdout.strip()


def test_importing_the_core_loads_neither_pymavlink_nor_rerun() -> None:
    code = (
        "import sys, sitl.core, sitl.vehicle;"
        "sim = sitl.core.simulation(); sim.arm(); sim.step(10);"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('pymavlink', 'rerun'));"
        "print(','.join(bad))"
    )
    got = _fresh_python(code)
    assert got == "", f"want no pymavlink/rerun loaded got {got}"


def test_importing_the_core_does_not_load_gymnasium_and_the_gym_loads_no_mavlink() -> None:
    code = (
        "import sys, sitl.core;"
        "core = sorted(m for m in sys.modules if m.split('.')[0] == 'gymnasium');"
        "import sitl.gym;"
        "gym = sorted(m for m in sys.modules if m.split('.')[0] in ('pymavlink', 'rerun'));"
        "print(len(core), ','.join(gym))"
    )
    got = _fresh_python(code)
    assert got == "0", (
        f"want gymnasium not loaded by sitl.core and no pymavlink/rerun by sitl.gym, got {got!r}"
    )
