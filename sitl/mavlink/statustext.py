"""STATUSTEXT encoding: the one place text becomes MAVLink (chunked as MAVLink 2 allows)."""

from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

#: Bytes of text per STATUSTEXT (MAVLink's field size).
STATUSTEXT_LEN = 50


class StatusTexts:
    """Encodes texts as STATUSTEXT messages; a long text becomes numbered chunks (one id)."""

    def __init__(self) -> None:
        self._text_id = 0

    def encode(self, text: str, severity: int) -> list[Any]:
        """The STATUSTEXT message(s) for one text (UTF-8, 50 bytes a chunk)."""
        data = text.encode("utf-8", "replace")
        chunks = [data[i : i + STATUSTEXT_LEN] for i in range(0, len(data), STATUSTEXT_LEN)]
        chunks = chunks or [b""]
        text_id = 0
        if len(chunks) > 1:
            self._text_id = (self._text_id % 65535) + 1
            text_id = self._text_id
        return [mavlink.MAVLink_statustext_message(severity, chunk, text_id, seq)
                for seq, chunk in enumerate(chunks)]  # fmt: skip
