"""What the vehicle says (STATUSTEXT), in order, each with the simulated time it was heard at.

A STATUSTEXT carries no time: a text is stamped with the vehicle's time since boot as its
latest telemetry gave it when the text arrived (ArduPilot and remus-sitl send a step's
telemetry before its texts, so that is the text's own step, or one of the 0.1 s before it
where no telemetry was due). A text longer than one STATUSTEXT's 50 bytes comes as chunks of
one ``id`` (MAVLink 2); they are joined here, and the text counts from its first chunk. A
text ends with a chunk shorter than 50 bytes, or, if its last chunk is exactly full, when the
next text arrives.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

#: Bytes of text per STATUSTEXT.
CHUNK_BYTES = 50
#: Texts kept (the oldest go first): a day of a chatty vehicle.
MAX_TEXTS = 10_000
#: MAV_SEVERITY_WARNING: this and the more severe ones (lower numbers) are named when shown.
WARNING: int = mavlink.MAV_SEVERITY_WARNING
#: MAV_SEVERITY names by number, from the dialect ("WARNING" for MAV_SEVERITY_WARNING).
SEVERITY_NAMES: dict[int, str] = {n: e.name.removeprefix("MAV_SEVERITY_")
                  for n, e in mavlink.enums["MAV_SEVERITY"].items()
                  if not e.name.endswith("_ENUM_END")}  # fmt: skip


@dataclass(frozen=True, slots=True)
class VehicleText:
    """One text the vehicle said.

    Attributes:
        t_s: The vehicle's simulated time since boot when it was heard (s; module docstring).
        severity: MAV_SEVERITY (0 emergency .. 4 warning .. 6 info, 7 debug).
        text: The text (chunks joined).
    """

    t_s: float
    severity: int
    text: str

    @property
    def level(self) -> str:
        """The severity's name (WARNING, INFO, ...)."""
        return SEVERITY_NAMES.get(self.severity, f"SEVERITY {self.severity}")


class TextLog:
    """The texts heard, numbered from 0 in the order they began (``MAX_TEXTS`` kept).

    Not thread-safe: the link fills and reads it under its lock.
    """

    def __init__(self, limit: int = MAX_TEXTS) -> None:
        self._limit = limit
        self._texts: list[VehicleText] = []
        self._dropped = 0  # numbers below this are gone
        #: Chunked texts not finished: id -> (its number, time, severity, chunks so far).
        self._open: dict[int, tuple[int, float, int, list[str]]] = {}
        self._started = 0  # texts begun (numbers handed out)
        self._done: dict[int, VehicleText] = {}  # finished, waiting for an earlier one

    @property
    def count(self) -> int:
        """Texts finished and kept in order so far (the next text's number)."""
        return self._dropped + len(self._texts)

    def add(self, t_s: float, msg: Any) -> None:
        """One STATUSTEXT heard at vehicle time ``t_s``."""
        text = char_field(msg.text)
        text_id = int(getattr(msg, "id", 0) or 0)
        for other in [i for i in self._open if i != text_id]:
            self._finish(other)  # a full last chunk: the next text ends it
        if not text_id:
            self._done[self._started] = VehicleText(t_s, int(msg.severity), text)
            self._started += 1
        else:
            if text_id not in self._open:
                self._open[text_id] = (self._started, t_s, int(msg.severity), [])
                self._started += 1
            self._open[text_id][3].append(text)
            if len(text.encode("utf-8", "replace")) < CHUNK_BYTES:
                self._finish(text_id)
        self._release()

    def since(self, number: int) -> list[VehicleText]:
        """The finished texts from number ``number`` on (those still kept)."""
        return self._texts[max(number - self._dropped, 0) :]

    def _finish(self, text_id: int) -> None:
        number, t_s, severity, chunks = self._open.pop(text_id)
        self._done[number] = VehicleText(t_s, severity, "".join(chunks))

    def _release(self) -> None:
        """Finished texts into the list, in the order they began (none skipped)."""
        while self.count in self._done:
            self._texts.append(self._done.pop(self.count))
            if len(self._texts) > self._limit:
                del self._texts[0]
                self._dropped += 1


def char_field(raw: Any) -> str:
    """A MAVLink char field as text: up to its first NUL, bytes read as UTF-8."""
    if isinstance(raw, bytes):
        raw = raw.decode("utf-8", "replace")
    return str(raw).split("\x00", 1)[0]
