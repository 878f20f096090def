"""The parameter file: values set through PARAM_SET kept between runs, as ArduPilot's eeprom.bin.

One text file per instance (``remus-sitl-I<N>.parm`` in the working directory by default, where
ArduPilot's SITL keeps its ``eeprom.bin``), in MAVProxy's ``NAME VALUE`` format, so
``param load`` reads it too. At start the stored values are applied over the defaults (the
command line's and the vehicle's); every accepted set of a kept parameter rewrites the file
(write a temporary file, then rename: a crash never leaves half a file). ``--wipe`` deletes
it first, ``--no-params`` keeps nothing. Unknown names (a parameter of another version) and
refused values are skipped with a log line, as ArduPilot skips what it no longer knows.
"""

from __future__ import annotations

import logging
import math
import os
from dataclasses import dataclass
from pathlib import Path

from sitl.mavlink.parameters import ParamTable

log = logging.getLogger(__name__)

HEADER = "# remus-sitl parameters: values set through PARAM_SET (remus-sitl --wipe resets)"


def default_path(instance: int) -> Path:
    """The parameter file of instance N (``-I N``) in the working directory."""
    return Path(f"remus-sitl-I{instance}.parm")


class ParamFileError(ValueError):
    """The parameter file cannot be read or written (one clear line)."""


@dataclass(frozen=True, slots=True)
class Loaded:
    """What a start read: the values applied and the lines skipped (with why)."""

    applied: int
    skipped: tuple[str, ...]


class ParamStore:
    """One parameter file (or none: ``path=None`` keeps nothing)."""

    def __init__(self, path: Path | None) -> None:
        self.path = path

    def exists(self) -> bool:
        """Whether the file is there."""
        return self.path is not None and self.path.is_file()

    def wipe(self) -> None:
        """Delete the file (``--wipe``)."""
        if self.path is not None:
            try:
                self.path.unlink(missing_ok=True)
            except OSError as exc:
                raise ParamFileError(f"cannot wipe {self.path}: {exc.strerror or exc}") from None

    def read(self) -> dict[str, float]:
        """NAME -> value of the file ({} when absent); bad lines raise with their number."""
        if not self.exists():
            return {}
        assert self.path is not None
        try:
            text = self.path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise ParamFileError(f"cannot read {self.path}: {exc}") from None
        out: dict[str, float] = {}
        for n, raw in enumerate(text.splitlines(), start=1):
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            parts = line.replace(",", " ").split()
            try:
                value = float(parts[1]) if len(parts) == 2 else math.nan
            except ValueError:
                value = math.nan
            if not math.isfinite(value):
                raise ParamFileError(f"{self.path}:{n}: want 'NAME VALUE', got {raw!r}")
            out[parts[0]] = value
        return out

    def load_into(self, table: ParamTable) -> Loaded:
        """Apply the file's values to ``table`` (their hooks run); returns what was skipped."""
        skipped: list[str] = []
        applied = 0
        for name, value in self.read().items():
            if table.index(name) is None:
                skipped.append(f"{name}: unknown parameter")
                continue
            result = table.set(name, value)
            if result.error is not None:
                skipped.append(result.error)
            else:
                applied += 1
        for why in skipped:
            log.warning("%s: skipped %s", self.path, why)
        return Loaded(applied, tuple(skipped))

    def save(self, table: ParamTable) -> None:
        """Write the kept values of ``table`` (atomically); a failure is logged, not raised."""
        if self.path is None:
            return
        lines = [HEADER] + [f"{name} {value!r}" for name, value in table.stored_values().items()]
        tmp = self.path.with_name(self.path.name + ".tmp")
        try:
            tmp.write_text("\n".join(lines) + "\n")
            os.replace(tmp, self.path)
        except OSError as exc:
            log.error("cannot write parameters to %s: %s", self.path, exc.strerror or exc)
