"""The kernel registry: numba by default, a compiled module's functions when one is loaded.

Each case runs in a fresh interpreter, as the choice is made once per process at the first
kernel defined. The "compiled module" here is a stand-in Python module with one function, so
the registry's switch to numba is tested without building anything (the real build:
``tests/sitl/test_aot_build.py``).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

from tests.sitl.sitl_client import REPO

#: A compiled module whose ``submerged_fraction`` answers 42 (a value the real one never
#: returns); every other kernel is then a stand-in until something needs numba.
FAKE = textwrap.dedent("""
    import json, sys, types
    fake = types.ModuleType("remus_kernels")
    fake.sitl__plant__kernel__submerged_fraction = lambda z, r: 42.0
    sys.modules["remus_kernels"] = fake
    import numpy as np
    from autopilot import jit
    from sitl.plant import kernel
    out = {"before": kernel.submerged_fraction(0.1, 0.2), "numba": "numba" in sys.modules,
           "stand_in": type(kernel.derivatives_kernel).__name__}
""")


def _run(code: str) -> dict[str, object]:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True,
                         text=True, timeout=600)  # fmt: skip
    assert out.returncode == 0, out.stderr
    return {**json.loads(out.stdout.splitlines()[-1]), "stderr": out.stderr}


def test_compiled_module_functions_are_the_kernels_without_numba():
    got = _run(FAKE + "print(json.dumps(out))")
    assert got["before"] == 42.0, f"want the compiled function's 42.0 got {got['before']}"
    assert got["numba"] is False, "want numba not imported when a compiled module is loaded"
    assert got["stand_in"] == "_StandIn", f"want a stand-in for derivatives_kernel got {got}"


def test_first_call_of_a_stand_in_makes_every_kernel_numba_s():
    code = FAKE + textwrap.dedent("""
        from sitl.plant import VehicleModel, load_params
        m = VehicleModel(load_params())
        s = m.initial_state(depth_m=5.0, u_m_s=1.5)
        d = np.empty(12)
        kernel.derivatives_kernel(s, 0.01, 0.0, 1500.0, m.coeffs, np.zeros(3), d)
        import numba
        out["after"] = kernel.submerged_fraction(0.1, 0.2)
        dispatcher = numba.core.registry.CPUDispatcher
        out["is_dispatcher"] = isinstance(kernel.submerged_fraction, dispatcher)
        ref = np.empty(12)
        kernel.derivatives_kernel.py_func(s, 0.01, 0.0, 1500.0, m.coeffs, np.zeros(3), ref)
        out["close"] = bool(np.allclose(d, ref, rtol=1e-12, atol=1e-12))
        print(json.dumps(out))
    """)
    got = _run(code)
    assert got["after"] != 42.0, "want numba's submerged_fraction after the switch"
    assert 0.0 < float(got["after"]) < 1.0, f"want a fraction in (0, 1) got {got['after']}"  # type: ignore[arg-type]
    assert got["is_dispatcher"], "want the module global rebound to numba's dispatcher"
    assert got["close"], "want the stand-in's result equal to the Python source's"
    assert "derivatives_kernel is not compiled ahead of time" in str(got["stderr"]), (
        f"want a warning naming the kernel got {got['stderr']!r}"
    )


def test_no_compiled_module_means_numba_dispatchers():
    code = textwrap.dedent("""
        import json, sys, numba
        from sitl.plant import kernel
        from autopilot import jit
        print(json.dumps({"d": isinstance(kernel.rk4_kernel, numba.core.registry.CPUDispatcher),
                          "loaded": jit.numba_loaded()}))
    """)
    got = _run(code)
    assert got["d"], f"want numba dispatchers by default got {got}"
    assert got["loaded"], f"want numba_loaded() by default got {got}"


def test_compiled_module_name_is_the_one_sitl_aot_loads():
    import sitl.aot
    from autopilot import jit

    assert sitl.aot.MODULE == jit.COMPILED_MODULE, (
        f"want one module name, got sitl.aot {sitl.aot.MODULE!r}, jit {jit.COMPILED_MODULE!r}"
    )
