"""Scripted inputs: MAVLink messages injected at exact simulated times (``--script FILE``).

The file is JSON: a list of objects ``{"t": SECONDS, "type": "MESSAGE_NAME", field: value,
...}``. Missing fields are 0 (``target_system`` / ``target_component`` default to the vehicle).
Each message is packed and parsed exactly as if it had come over the wire (float32 rounding
included) from sysid 255 / compid 190, and is applied at the step boundary ``round(t / dt)``
before any network input of that step. Replies are dropped. This is what makes a run
reproducible: the same script gives the same trajectory at every speed-up.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

SCRIPT_SYSID, SCRIPT_COMPID = 255, 190


class ScriptError(ValueError):
    """A script file is malformed (the message names the file and the entry)."""


def _default(cls: Any, name: str) -> Any:
    i = cls.ordered_fieldnames.index(name)
    length = cls.array_lengths[i]
    ftype = cls.fieldtypes[cls.fieldnames.index(name)]
    if ftype == "char":
        return b""
    return [0] * length if length else 0


def build_message(entry: dict[str, Any], *, target: tuple[int, int]) -> Any:
    """One script entry -> a pymavlink message as received from the wire.

    Raises:
        ScriptError: unknown message type or field, or a value that does not encode.
    """
    kind = str(entry.get("type", ""))
    cls = getattr(mavlink, f"MAVLink_{kind.lower()}_message", None)
    if cls is None:
        raise ScriptError(f"unknown message type {kind!r}")
    fields = {k: v for k, v in entry.items() if k not in ("t", "type")}
    unknown = sorted(set(fields) - set(cls.fieldnames))
    if unknown:
        raise ScriptError(f"{kind}: unknown field(s) {unknown}")
    defaults = {"target_system": target[0], "target_component": target[1], "target": target[0]}
    args = []
    for name in cls.fieldnames:
        value = fields.get(name, defaults.get(name, _default(cls, name)))
        args.append(value.encode() if isinstance(value, str) else value)
    sender = mavlink.MAVLink(None, srcSystem=SCRIPT_SYSID, srcComponent=SCRIPT_COMPID)
    try:
        buf = cls(*args).pack(sender)
    except Exception as exc:
        raise ScriptError(f"{kind}: cannot encode: {exc}") from None
    parser = mavlink.MAVLink(None)
    return parser.parse_buffer(buf)[0]


def load_script(path: str | Path, *, dt: float, target: tuple[int, int]) -> list[tuple[int, Any]]:
    """Read a script: (step, message) pairs in file order.

    Raises:
        ScriptError: unreadable file, bad JSON or a bad entry.
    """
    p = Path(path)
    try:
        doc = json.loads(p.read_text())
    except (OSError, ValueError) as exc:
        raise ScriptError(f"{p}: cannot read script: {exc}") from None
    if not isinstance(doc, list):
        raise ScriptError(f"{p}: expected a JSON list of messages")
    out = []
    for i, entry in enumerate(doc):
        if not isinstance(entry, dict):
            raise ScriptError(f"{p}: entry {i}: expected an object")
        t = entry.get("t")
        if not isinstance(t, int | float) or not math.isfinite(t) or t < 0:
            raise ScriptError(f"{p}: entry {i}: 't' must be a time >= 0 s")
        try:
            out.append((round(t / dt), build_message(entry, target=target)))
        except ScriptError as exc:
            raise ScriptError(f"{p}: entry {i}: {exc}") from None
    return out
