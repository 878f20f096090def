"""Compile the SITL's kernels ahead of time (``remus-sitl --build-kernels``).

    python -m sitl.aot_build [DIR]

``numba.pycc`` compiles the kernels of ``sitl.aot.EXPORTS`` (the same Python functions numba
compiles on the fly, never a copy) for this CPU into one CPython extension module, written
atomically to ``sitl.aot.module_path(DIR)`` (DIR: ``sitl.aot.cache_root()``); older builds
there are pruned to the newest ``sitl.aot.KEEP_BUILDS``. The argument
types come from the kernels themselves: a short flight in the ``coastal_survey`` ocean runs
every one of them through numba first, and each must have been compiled for exactly one (so
build in a process of its own, as the command does).

``numba.pycc`` is deprecated upstream; a numba without it only costs start-up time (the SITL
then compiles with numba as before). Building needs setuptools and a C compiler.
"""

from __future__ import annotations

import importlib
import os
import sys
import tempfile
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from sitl import aot


class BuildError(Exception):
    """The kernels could not be compiled ahead of time (the message says why)."""


def _dispatchers() -> dict[str, Any]:
    """The numba dispatcher of every exported kernel, each compiled by a short flight."""
    from autopilot import jit
    from sitl.core import simulation

    jit.jit_all()  # numba's in this process, even if compiled ones were loaded
    sim = simulation(environment="coastal_survey", seed=1)
    sim.warm_up()
    sim.arm()
    sim.set_mode("GUIDED")
    sim.set_rpm(1500)
    sim.set_depth(5.0)
    sim.step(20)
    sim.imu()  # RAW_IMU: the plant's derivatives from Python
    from sitl.core import KeptSteps
    from sitl.mavlink import state_telemetry as tm  # the telemetry framer, on the same flight
    from sitl.mavlink import status_values as su
    from sitl.mavlink.pilot_telemetry import DEFAULT_SERVO_FUNCTIONS

    servo = tm.servo_outputs(DEFAULT_SERVO_FUNCTIONS)
    inputs = tm.inputs(sim, 0, 0, servo)
    tm.StateFramer().frames(tm.ALL, inputs, 0, 1, 1)
    no = np.zeros(0, dtype=np.int64)
    tm.StateFramer().kept(KeptSteps(), 0, (no, no), np.array(inputs[2:17]),
                          np.zeros(su.N_STATUS), live_pitch=False, dt=sim.dt, unix0_us=0.0,
                          servo=servo, coeffs=sim.model.coeffs, seq=0, sysid=1,
                          compid=1)  # fmt: skip
    found = jit.jit_all()
    missing = [n for n in aot.EXPORTS if n not in found]
    if missing:
        raise BuildError(f"no kernel named {', '.join(missing)}")
    return {n: found[n] for n in aot.EXPORTS}


def build(root: Path | None = None) -> Path:
    """Compile the exported kernels; returns the module's path (see the module doc).

    Raises:
        BuildError: numba has no pycc, a kernel has no single signature, or compiling failed.
    """
    try:
        with warnings.catch_warnings():  # its deprecation: the module doc says what it means
            warnings.simplefilter("ignore")
            pycc: Any = importlib.import_module("numba.pycc")  # untyped: numba's own
    except ImportError as exc:
        raise BuildError(f"this numba cannot compile ahead of time ({exc})") from None
    from autopilot.jit import export_name

    target = aot.module_path(root)
    cc = pycc.CC(aot.MODULE)
    cc.target_cpu = "host"  # what numba compiles for on the fly: the same instructions
    cc.verbose = False
    for name, dispatcher in _dispatchers().items():
        signatures = dispatcher.nopython_signatures
        if len(signatures) != 1:
            raise BuildError(f"{name} was compiled for {len(signatures)} signatures, want 1 "
                             "(build in a fresh process: python -m sitl.aot_build)")  # fmt: skip
        cc.export(export_name(name), signatures[0])(dispatcher.py_func)
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=target.parent, prefix=".build-") as tmp:
        cc.output_dir = tmp
        try:
            cc.compile()
        except Exception as exc:  # distutils, the C compiler, the linker: one clear line
            raise BuildError(f"compiling failed: {type(exc).__name__}: {exc}") from None
        built = Path(tmp) / target.name
        if not built.is_file():
            raise BuildError(f"the compiler wrote no {target.name}")
        os.replace(built, target)  # atomic: a starting SITL sees the old file or the new one
    aot.prune(target.parent.parent, keep=target.parent.name)
    return target


def main(argv: list[str] | None = None) -> int:
    """Build; prints where the module went. Exit code 0, or 1 with the reason on stderr."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) > 1 or any(a.startswith("-") for a in args):
        print("usage: python -m sitl.aot_build [DIR]", file=sys.stderr)
        return 2
    try:
        path = build(Path(args[0]) if args else None)
    except (BuildError, OSError) as exc:
        print(f"remus-sitl: error: kernels not compiled: {exc}", file=sys.stderr)
        return 1
    print(f"kernels compiled ahead of time: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
