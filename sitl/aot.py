"""Ahead-of-time compiled kernels for the SITL process: where they live, and loading them.

``remus-sitl --build-kernels`` (``sitl.aot_build``) compiles the kernels the SITL calls from
Python (``EXPORTS``) with ``numba.pycc`` into an ordinary CPython extension module, from the
same functions numba compiles on the fly. ``activate()``, called by ``remus-sitl`` before
anything defines a kernel, loads it when it matches this checkout, numba, numpy, Python and
CPU, and hands it to ``autopilot.jit``: the process then starts without importing numba.
When the module is absent, stale or does not load, nothing changes: numba compiles (or loads
from its cache) as it always did.

The module lives in ``$REMUS_KERNEL_DIR`` (default ``$XDG_CACHE_HOME/remus-sitl/kernels``,
else ``~/.cache/remus-sitl/kernels``), in a folder named by ``key()``: a hash of every source
file that can reach a kernel (the ``autopilot`` package and ``sitl.core``, ``sitl.plant``,
``sitl.ocean``, the telemetry framer's files), numba's and numpy's versions, the Python and
the CPU. ``REMUS_KERNELS=jit`` makes the process use numba even when the module is there.
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import os
import platform
import shutil
import sys
from pathlib import Path
from types import ModuleType

#: The kernels the SITL calls from Python (``autopilot.jit.name_of``), found by wrapping
#: every dispatcher of a flying SITL with and without an ocean, and by the warning of any
#: other kernel called from Python in the test suite's SITL processes: the armed step, the
#: ocean step, the disarmed plant step, the steady steps, the IMU's derivatives (RAW_IMU), the
#: framer of the default streams' telemetry (of a step's inputs, and of a block's kept steps),
#: and what the start-up calls once.
EXPORTS = (
    "sitl.plant.kernel.derivatives_kernel",
    "sitl.core.compiled.measured_vehicle_step",
    "sitl.core.compiled.measured_vehicle_step_row",
    "sitl.core.compiled.put_row",
    "sitl.core.compiled.steady_steps",
    "sitl.core.compiled.steady_ocean_steps",
    "sitl.ocean.kernel.ocean_step",
    "sitl.mavlink.state_frames.state_frames",
    "sitl.mavlink.state_frames.kept_frames",
    "sitl.ocean.navigation.nav_reset",
    "sitl.ocean.sensors.gps.antenna_depth",
    "sitl.plant.kernel.rk4_kernel",
    "sitl.plant.kernel.submerged_fraction",
)
#: The extension module's name (its ``PyInit_`` symbol), ``autopilot.jit.COMPILED_MODULE``
#: (not imported from there: importing ``autopilot`` defines kernels; a test checks both).
MODULE = "remus_kernels"
#: Hex digits of ``key()``.
KEY_LENGTH = 24
#: The packages whose sources are hashed into the key (what a kernel can read).
SOURCE_PACKAGES = ("autopilot", "sitl/core", "sitl/plant", "sitl/ocean", "sitl/ocean/sensors")
#: Single files hashed as well: what is exported and how it is built, the telemetry framer
#: with what it inlines, and the battery's tick the steady steps inline.
SOURCE_FILES = ("sitl/aot.py", "sitl/aot_build.py", "sitl/geo.py", "sitl/mavlink/state_frames.py",
                "sitl/mavlink/state_values.py", "sitl/mavlink/status_values.py",
                "sitl/vehicle/battery.py", "sitl/vehicle/energy.py", "sitl/vehicle/failsafe.py",
                "sitl/vehicle/modes.py", "sitl/vehicle/pwm.py")  # fmt: skip

#: Builds ``prune`` keeps in the cache root (the newest; one is this checkout's).
KEEP_BUILDS = 3

#: What ``activate`` found, one line for the log ("" before it ran).
status = ""


def cache_root() -> Path:
    """The folder holding the compiled modules (``REMUS_KERNEL_DIR`` or the user cache)."""
    if d := os.environ.get("REMUS_KERNEL_DIR"):
        return Path(d)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "remus-sitl" / "kernels"


def _cpu() -> bytes:
    """The CPU as the compiled code depends on it (model and flags on Linux)."""
    try:
        text = Path("/proc/cpuinfo").read_text(errors="replace")
    except OSError:
        return f"{platform.machine()} {platform.processor()}".encode()
    lines = text.split("\n\n", 1)[0].splitlines()
    keep = ("vendor_id", "cpu family", "model", "model name", "flags", "Features", "CPU part")
    return "\n".join(ln for ln in lines if ln.split(":")[0].strip() in keep).encode()


def _package_dir(name: str) -> Path:
    spec = importlib.util.find_spec(name)  # finds, does not import
    if spec is None or not spec.submodule_search_locations:
        raise ModuleNotFoundError(name)
    return Path(next(iter(spec.submodule_search_locations)))


def key() -> str:
    """The hash naming this checkout's compiled module (sources, numba, numpy, Python, CPU)."""
    import numpy

    h = hashlib.sha256()
    h.update((_package_dir("numba") / "_version.py").read_bytes())
    h.update(
        f"{numpy.__version__}|{sys.version}|{importlib.machinery.EXTENSION_SUFFIXES[0]}".encode()
    )
    h.update(_cpu())
    root = _package_dir("sitl").parent
    files = [p for d in SOURCE_PACKAGES for p in sorted((root / d).glob("*.py"))]
    for path in files + [root / f for f in SOURCE_FILES]:
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:KEY_LENGTH]


def module_path(root: Path | None = None) -> Path:
    """Where this checkout's compiled module is (or would be) for this interpreter."""
    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    return (root or cache_root()) / key() / f"{MODULE}{suffix}"


def prune(root: Path, *, keep: str, count: int = KEEP_BUILDS) -> list[Path]:
    """Delete older builds in ``root``: all but the ``count`` newest, never ``keep``'s.

    A build is a folder named like ``key()`` holding a ``MODULE`` file; anything else in
    ``root`` is left alone. Other checkouts or versions on the machine share the root, so a
    few builds stay (a pruned one only costs its SITL the numba start until it is rebuilt).

    Returns:
        The folders deleted.
    """
    builds = [d for d in root.iterdir() if d.is_dir() and _is_build(d)] if root.is_dir() else []
    builds.sort(key=lambda d: (d.name == keep, d.stat().st_mtime), reverse=True)
    gone = []
    for d in builds[max(count, 1) :]:
        if d.name != keep:
            shutil.rmtree(d, ignore_errors=True)
            gone.append(d)
    return gone


def _is_build(d: Path) -> bool:
    name = d.name
    return (len(name) == KEY_LENGTH and all(c in "0123456789abcdef" for c in name)
            and any(p.name.startswith(MODULE + ".") for p in d.iterdir()))  # fmt: skip


def load(path: Path) -> ModuleType:
    """Load the compiled module at path as ``MODULE`` (``sys.modules``), for ``autopilot.jit``.

    Raises:
        ImportError: The module does not load.
    """
    spec = importlib.util.spec_from_file_location(MODULE, path)
    if spec is None or spec.loader is None:
        raise ImportError(f"{path} is not an extension module")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    sys.modules[MODULE] = module
    return module


def activate() -> bool:
    """Use the compiled kernels if they are there and match; True if so (see ``status``).

    Call before anything imports ``autopilot`` (which defines kernels); never raises.
    """
    global status
    if os.environ.get("REMUS_KERNELS", "").lower() == "jit":
        status = "kernels: numba (REMUS_KERNELS=jit)"
        return False
    if "autopilot" in sys.modules:
        status = "kernels: numba (kernels were defined before the compiled ones could load)"
        return False
    try:
        path = module_path()
    except (OSError, ModuleNotFoundError) as exc:
        status = f"kernels: numba (could not key the compiled kernels: {exc})"
        return False
    if not path.is_file():
        status = ("kernels: numba; `remus-sitl --build-kernels` compiles them ahead of time "
                  "for a faster start")  # fmt: skip
        return False
    try:
        load(path)
    except (ImportError, OSError) as exc:
        status = f"kernels: numba (the compiled kernels did not load: {exc})"
        return False
    status = f"kernels: compiled ahead of time ({path})"
    return True
