"""pytest plugin: a ``sitl`` fixture yielding a Vehicle connected to a fresh SITL.

Registered as the ``remus_sitl`` pytest11 entry point, so after installing the package::

    def test_dive(sitl):
        sitl.arm()
        sitl.set_mode("GUIDED")
        sitl.set_rpm(1500)  # a torpedo dives under way
        sitl.set_depth(10)
        sitl.wait_until(depth_m=Near(10, tol=0.2), timeout_s=120)

Each test gets its own SITL (``--speedup max``, loopback, free port, ``--no-record``) and it
is stopped afterwards in bounded time. ``--sitl-record DIR`` records every test to
``DIR/<test name>.rrd``; ``@pytest.mark.sitl_args("--home", "...")`` adds SITL arguments;
the ``sitl_process`` fixture gives the underlying :class:`ground.spawn.SpawnedSitl`.
MAVLink 2 signing: ``--sitl-signing-key KEY`` (every test) or
``@pytest.mark.sitl_signing_key("KEY")`` (one test) starts the SITL with ``--signing-key`` and
signs the Vehicle's link with the same key; KEY is 64 hex digits or a passphrase (SHA-256).

Lock-step: ``@pytest.mark.sitl_lockstep`` (one test) or ``--sitl-lockstep`` (every test)
starts the SITL ``--paused`` and hands over a Vehicle that drives simulated time itself
(:meth:`ground.vehicle.Vehicle.pause`): time moves only in ``sitl.step(n)``,
``sitl.sleep(s)``, ``sitl.sleep_until(t)`` and ``sitl.wait_until(...)``, so the test sees
the same samples, and passes or fails the same way, on any machine and under any load.
``@pytest.mark.sitl_lockstep(chunk_s=0.5)`` sets the most simulated time one step request
runs (default 1 s).
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path

import pytest

from ground.connection import signing_key
from ground.spawn import SpawnedSitl, spawn_sitl
from ground.vehicle import Vehicle


def pytest_addoption(parser: pytest.Parser) -> None:
    """Add ``--sitl-record DIR``, ``--sitl-lockstep`` and ``--sitl-signing-key KEY``."""
    group = parser.getgroup("remus-sitl")
    group.addoption(
        "--sitl-record",
        metavar="DIR",
        default=None,
        help="record every sitl fixture run to DIR/<test name>.rrd (default: no recording)",
    )
    group.addoption(
        "--sitl-lockstep",
        action="store_true",
        default=False,
        help="start every sitl fixture paused and drive its time from the test (repeatable)",
    )
    group.addoption(
        "--sitl-signing-key",
        metavar="KEY",
        default=None,
        help="MAVLink 2 signing for every sitl fixture: 64 hex digits or a passphrase",
    )


def pytest_configure(config: pytest.Config) -> None:
    """Register the ``sitl_args``, ``sitl_signing_key`` and ``sitl_lockstep`` markers."""
    config.addinivalue_line(
        "markers", "sitl_args(*args): extra command-line arguments for the sitl fixture's SITL"
    )
    config.addinivalue_line(
        "markers", "sitl_signing_key(key): MAVLink 2 signing key for the sitl fixture (hex or text)"
    )
    config.addinivalue_line(
        "markers",
        "sitl_lockstep(chunk_s=1.0): the sitl fixture starts paused; the test drives its time",
    )


@pytest.fixture
def sitl_process(request: pytest.FixtureRequest) -> Iterator[SpawnedSitl]:
    """A running SITL process (with ``.vehicle`` connected); stopped after the test."""
    marker = request.node.get_closest_marker("sitl_args")
    extra = tuple(str(a) for a in marker.args) if marker else ()
    record_dir = request.config.getoption("sitl_record")
    record = None
    if record_dir:
        Path(record_dir).mkdir(parents=True, exist_ok=True)
        record = Path(record_dir) / (re.sub(r"[^\w.-]+", "_", request.node.name) + ".rrd")
    key_marker = request.node.get_closest_marker("sitl_signing_key")
    key_text = key_marker.args[0] if key_marker else request.config.getoption("sitl_signing_key")
    key = signing_key(str(key_text)) if key_text else None
    lock = request.node.get_closest_marker("sitl_lockstep")
    lockstep = lock is not None or bool(request.config.getoption("sitl_lockstep"))
    sim = spawn_sitl(record=record, extra_args=extra, signing_key=key, lockstep=lockstep)
    try:
        if lock is not None and lock.kwargs:
            sim.vehicle.pause(**lock.kwargs)  # already paused: only the chunk changes
        yield sim
    finally:
        sim.stop()


@pytest.fixture
def sitl(sitl_process: SpawnedSitl) -> Vehicle:
    """A :class:`ground.Vehicle` connected to a fresh SITL running as fast as possible."""
    return sitl_process.vehicle
