"""Start a SITL process on a free loopback port, connect to it and stop it again.

The ground side binds ``udpin:127.0.0.1:0`` first (the kernel picks a free port, no race),
then starts ``python -m sitl --out udpout:127.0.0.1:<port> ...`` and waits for its HEARTBEAT.
The SITL compiles its kernels before its first HEARTBEAT on the first run after an install
(seconds here, minutes on a slow machine), so that wait is long and says what it waits for.
With ``lockstep=True`` the SITL starts ``--paused`` and the Vehicle drives its time
(:meth:`ground.vehicle.Vehicle.pause`). Stopping sends SIGINT (the SITL closes its
recording), waits, and kills only as a last resort.
"""

from __future__ import annotations

import logging
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from ground.errors import ConnectError, GroundError
from ground.vehicle import Vehicle

_log = logging.getLogger(__name__)
STOP_TIMEOUT_S = 10.0  # wall seconds a SITL gets to exit after SIGINT
#: Wall seconds to wait for the first HEARTBEAT: a cold compile of the kernels (first run
#: after an install) takes ~5 s on the reference machine; machines 5x slower, and more
#: compiled code later, must still fit.
CONNECT_TIMEOUT_S = 600.0
#: Say what we are waiting for once the first HEARTBEAT is this late (wall s), and again
#: every PROGRESS_EVERY_S.
PROGRESS_AFTER_S = 5.0
PROGRESS_EVERY_S = 30.0
_LOG_TAIL_CHARS = 600


class SpawnError(GroundError):
    """The SITL process could not be started or did not come up."""


@dataclass(slots=True, kw_only=True)
class SpawnedSitl:
    """A running SITL process and the Vehicle connected to it."""

    process: subprocess.Popen[bytes]
    vehicle: Vehicle
    record_path: Path | None
    log_path: Path
    command: list[str]

    def log_tail(self) -> str:
        """The last lines the SITL printed (for error messages)."""
        try:
            text = self.log_path.read_text(errors="replace")
        except OSError:
            return ""
        return text[-_LOG_TAIL_CHARS:].strip()

    def stop(self, timeout_s: float = STOP_TIMEOUT_S) -> int:
        """Close the link, SIGINT the process, wait (kill after ``timeout_s``); return its code.

        Its lifeline (standard input) is closed last. Should this process end without calling
        ``stop`` (killed, a CI job's timeout), the kernel closes it, and the SITL stops.
        """
        self.vehicle.close()
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                _log.warning("SITL pid %d ignored SIGINT for %g s; killing", self.process.pid,
                             timeout_s)  # fmt: skip
                self.process.kill()
                self.process.wait(timeout=timeout_s)
        if self.process.stdin is not None:
            self.process.stdin.close()
        return int(self.process.returncode)


def sitl_command(
    port: int,
    *,
    speedup: str = "max",
    record: Path | None = None,
    extra_args: Sequence[str] = (),
    python: str = sys.executable,
    signing_key: bytes | None = None,
    module: str = "sitl",
) -> list[str]:
    """The SITL command line sending MAVLink to ``udpout:127.0.0.1:<port>``.

    ``module`` is the program (``python -m MODULE``): remus-sitl's ``sitl``, or another that
    takes remus-sitl's options (a campaign's vehicle, ``ground.campaign.host``).
    """
    cmd = [python, "-m", module, "--speedup", speedup, "--out", f"udpout:127.0.0.1:{port}"]
    cmd += ["--no-params"]  # a spawned vehicle starts from the defaults and keeps nothing
    cmd += ["--record", str(record)] if record is not None else ["--no-record"]
    if signing_key is not None:
        cmd += ["--signing-key", signing_key.hex()]
    return cmd + list(extra_args)


def spawn_sitl(
    *,
    speedup: str = "max",
    record: Path | None = None,
    extra_args: Sequence[str] = (),
    connect_timeout_s: float = CONNECT_TIMEOUT_S,
    ack_timeout_s: float = 3.0,
    signing_key: bytes | None = None,
    lockstep: bool = False,
    progress: Callable[[str], None] | None = None,
    module: str = "sitl",
) -> SpawnedSitl:
    """Start a SITL and return it connected.

    Args:
        speedup: the SITL's ``--speedup`` value (``max`` = as fast as possible); in lock-step
            the pacing of the steps the client asks for.
        record: recording path (``--record``), or None for ``--no-record``.
        extra_args: further SITL arguments.
        connect_timeout_s: wall seconds to wait for the first HEARTBEAT (a first run
            compiles kernels before it).
        ack_timeout_s: the Vehicle's ACK timeout (wall s).
        signing_key: 32-byte MAVLink 2 signing key for both the SITL (``--signing-key``)
            and the Vehicle, or None for no signing.
        lockstep: start ``--paused`` and put the Vehicle in lock-step (it drives time).
        progress: called with a line of text while the first HEARTBEAT is late (default:
            the logger at INFO).
        module: the program to start (``python -m MODULE``, see :func:`sitl_command`).

    Raises:
        SpawnError: the process exited early or never sent a HEARTBEAT.
    """
    vehicle = Vehicle.listen("udpin:127.0.0.1:0", ack_timeout_s=ack_timeout_s)
    port = vehicle.local_port
    assert port is not None
    if signing_key is not None and len(signing_key) != 32:
        vehicle.close()
        raise ValueError(f"signing_key must be 32 bytes, got {len(signing_key)}")
    extra = ["--paused", *extra_args] if lockstep else list(extra_args)
    cmd = sitl_command(port, speedup=speedup, record=record, extra_args=extra,
                       signing_key=signing_key, module=module)  # fmt: skip
    cmd.append("--lifeline")  # its input is our pipe: if we die, even killed, it stops
    fd, log_name = tempfile.mkstemp(prefix="remus-sitl-", suffix=".log")
    try:
        process = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=fd,
                                   stderr=subprocess.STDOUT, env=_child_env())  # fmt: skip
    except OSError as exc:
        vehicle.close()
        raise SpawnError(f"cannot start {' '.join(cmd)}: {exc}") from exc
    finally:
        os.close(fd)
    sim = SpawnedSitl(process=process, vehicle=vehicle, record_path=record,
                      log_path=Path(log_name), command=cmd)  # fmt: skip
    try:
        _wait_up(sim, connect_timeout_s, signing_key, progress or _log.info)
        if lockstep:
            vehicle.pause()
    except BaseException:
        sim.stop(timeout_s=3.0)
        raise
    return sim


def _child_env() -> dict[str, str]:
    env = dict(os.environ)
    # Let ``python -m sitl`` find the package when running from a source tree.
    here = str(Path(__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (here, env.get("PYTHONPATH")) if p)
    env.setdefault("PYTHONUNBUFFERED", "1")
    return env


def _wait_up(
    sim: SpawnedSitl, timeout_s: float, signing_key: bytes | None, say: Callable[[str], None]
) -> None:
    start = time.monotonic()
    deadline, next_say = start + timeout_s, start + PROGRESS_AFTER_S
    while True:
        if (now := time.monotonic()) >= next_say:
            waited = f" ({now - start:.0f} s)" if next_say > start + PROGRESS_AFTER_S else ""
            say(f"waiting for the SITL{waited} (the first run compiles kernels)...")
            next_say = now + PROGRESS_EVERY_S
        if sim.process.poll() is not None:
            raise SpawnError(
                f"SITL exited with code {sim.process.returncode} before sending a heartbeat: "
                + (sim.log_tail().splitlines() or ["(no output)"])[-1]
            )
        try:
            sim.vehicle.wait(timeout_s=0.5, signing_key=signing_key)
            return
        except ConnectError:
            if time.monotonic() > deadline:
                raise SpawnError(
                    f"SITL (pid {sim.process.pid}) sent no heartbeat within {timeout_s:g} s"
                ) from None
