"""The one way the autopilot's per-step math is compiled: ``jitable`` functions.

A ``jitable`` function is plain Python when Python calls it and is compiled into the numba
code that calls it (``numba.extending.register_jitable``). So the control law has one
implementation: the compiled entry points in ``autopilot.law`` (and the SITL's compositions
of the plant kernel with the law) inline these functions, while tests and Python callers run
the same source directly. Numba ignores the annotations; mypy reads them.

Numba caches a compiled entry point against its own file only: after editing a ``jitable``
helper in another module, the cached entry point in ``__pycache__`` is stale until that
file changes too (a fresh install or ``NUMBA_CACHE_DIR`` rebuilds everything).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

from numba.extending import register_jitable

F = TypeVar("F", bound=Callable[..., Any])


def jitable(fn: F) -> F:
    """Mark fn as compilable inside numba code; from Python it stays the plain function.

    Args:
        fn: A function of numbers and float64 arrays that numba can compile.

    Returns:
        fn itself.
    """
    register_jitable(fn)  # registers fn for numba and returns it unchanged
    return fn
