"""The one way the per-step math is compiled: ``jitable`` helpers and ``kernel`` entry points.

A ``jitable`` function is plain Python when Python calls it and is compiled into the numba
code that calls it (``numba.extending.register_jitable``). So the control law has one
implementation: the compiled entry points in ``autopilot.law`` (and the SITL's compositions
of the plant kernel with the law) inline these functions, while tests and Python callers run
the same source directly. Numba ignores the annotations; mypy reads them.

A ``kernel`` is what ``numba.njit(cache=True)`` makes of a function (``kernel(parallel=True)``
for numba's threads): by default exactly that, a numba dispatcher compiled on its first call
and cached on disk. A process may instead hand this registry ahead-of-time compiled
module before the first kernel is defined (loaded as ``COMPILED_MODULE``; the SITL's
``sitl.aot`` does, and ``sitl.aot_build`` compiles it with ``numba.pycc`` from these same
functions). Then a kernel found among them
*is* the compiled function, numba is not imported, and every other kernel is a stand-in that,
when first called, imports numba and turns every kernel of the process into its dispatcher
(``jit_all``), so anything numba could compile before still compiles, only later.

Numba caches a compiled entry point against its own file only: after editing a ``jitable``
helper in another module, the cached entry point in ``__pycache__`` is stale until that
file changes too (a fresh install or ``NUMBA_CACHE_DIR`` rebuilds everything).
"""

from __future__ import annotations

import logging
import sys
from collections.abc import Callable
from types import ModuleType
from typing import Any, TypeVar, overload

F = TypeVar("F", bound=Callable[..., Any])

log = logging.getLogger("remus-sitl")

#: The ahead-of-time compiled module's name: loaded under it (``sys.modules``) before the
#: first kernel is defined, its functions are the kernels (``sitl.aot.MODULE`` loads it).
COMPILED_MODULE = "remus_kernels"


class _State:
    """The process's registry: one instance, ``_STATE``."""

    def __init__(self) -> None:
        #: None until the first kernel or jitable is defined; then True (numba) or False.
        self.jit: bool | None = None
        #: The ahead-of-time compiled module, when one was loaded before the first kernel.
        self.compiled: ModuleType | None = None
        #: Every kernel defined: (function, its njit options, what callers hold now).
        self.kernels: list[tuple[Callable[..., Any], dict[str, Any], Any]] = []
        #: jitable functions not yet registered with numba (ahead-of-time mode only).
        self.pending_jitables: list[Callable[..., Any]] = []


_STATE = _State()


def name_of(fn: Callable[..., Any]) -> str:
    """A kernel's name: ``module.qualname`` of its Python function."""
    return f"{fn.__module__}.{fn.__qualname__}"


def export_name(name: str) -> str:
    """A kernel's function name in the ahead-of-time compiled module."""
    return name.replace(".", "__")


def numba_loaded() -> bool:
    """True once numba compiles this process's kernels (never, if all were ahead of time)."""
    return _STATE.jit is True


def _decide() -> bool:
    """Whether kernels are numba's (fixed at the first kernel or jitable defined)."""
    if _STATE.jit is None:
        _STATE.compiled = sys.modules.get(COMPILED_MODULE)
        _STATE.jit = _STATE.compiled is None
    return _STATE.jit


def prange(*args: int) -> range:
    """``numba.prange`` in a parallel kernel; ``range`` from Python."""
    return range(*args)


def _njit(fn: Callable[..., Any], options: dict[str, Any]) -> Any:
    """Numba's dispatcher of fn (this module's ``prange`` in its globals becomes numba's)."""
    import numba

    if options.get("parallel"):
        g = fn.__globals__
        for key in [k for k, v in g.items() if v is prange]:
            g[key] = numba.prange
    return numba.njit(cache=True, **options)(fn)


class _StandIn:
    """A kernel not compiled ahead of time: on its first call every kernel becomes numba's."""

    def __init__(self, fn: Callable[..., Any]) -> None:
        self.py_func = fn
        self.__name__ = fn.__name__
        self.__doc__ = fn.__doc__

    def __call__(self, *args: Any) -> Any:
        return jit_all(reason=name_of(self.py_func))[name_of(self.py_func)](*args)


@overload
def kernel(fn: Callable[..., Any], /) -> Any: ...
@overload
def kernel(*, parallel: bool = False) -> Callable[[Callable[..., Any]], Any]: ...
def kernel(fn: Callable[..., Any] | None = None, /, *, parallel: bool = False) -> Any:
    """``numba.njit(cache=True)`` of fn, or its ahead-of-time compiled twin (``COMPILED_MODULE``).

    Args:
        fn: A function numba can compile (numbers, float64 arrays, tuples of them).
        parallel: Compile with numba's threads (``prange``); never ahead of time.

    Returns:
        What callers call: a numba dispatcher, the compiled function, or a stand-in (typed
        ``Any``, as numba's dispatchers are).
    """
    options = {"parallel": True} if parallel else {}

    def make(f: Callable[..., Any]) -> Any:
        if _decide():
            made = _njit(f, options)
        else:
            made = getattr(_STATE.compiled, export_name(name_of(f)), None)
            if parallel or made is None:
                made = _StandIn(f)
        _STATE.kernels.append((f, options, made))
        return made

    return make if fn is None else make(fn)


def jitable(fn: F) -> F:
    """Mark fn as compilable inside numba code; from Python it stays the plain function.

    Args:
        fn: A function of numbers and float64 arrays that numba can compile.

    Returns:
        fn itself.
    """
    if _decide():
        from numba.extending import register_jitable

        register_jitable(fn)  # registers fn for numba and returns it unchanged
    else:
        _STATE.pending_jitables.append(fn)
    return fn


def jit_all(*, reason: str = "") -> dict[str, Any]:
    """Make every kernel numba's (a no-op if they are); returns the dispatchers by name.

    What held a compiled function or a stand-in in any loaded module's globals now holds
    the dispatcher, so numba, compiling a caller, finds dispatchers there.

    Args:
        reason: The kernel that needs numba, for a warning that names it ("": no warning).
    """
    if _STATE.jit is not True:
        from numba.extending import register_jitable

        _STATE.jit = True
        for fn in _STATE.pending_jitables:
            register_jitable(fn)
        _STATE.pending_jitables.clear()
        # id -> (what callers held, its dispatcher): the old object stays referenced here,
        # so no dispatcher made in this loop can take over its id
        swap: dict[int, tuple[Any, Any]] = {}
        for i, (fn, options, made) in enumerate(_STATE.kernels):
            dispatcher = _njit(fn, options)
            swap[id(made)] = (made, dispatcher)
            _STATE.kernels[i] = (fn, options, dispatcher)
        for module in list(sys.modules.values()):
            g = getattr(module, "__dict__", None)
            if isinstance(g, dict):
                for key in [k for k, v in g.items() if id(v) in swap and swap[id(v)][0] is v]:
                    g[key] = swap[id(g[key])][1]
        if reason:
            log.warning("kernel %s is not compiled ahead of time: numba compiles from here on",
                        reason)  # fmt: skip
    return {name_of(fn): made for fn, _, made in _STATE.kernels}
