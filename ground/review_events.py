"""The warnings and errors of a remus-sitl recording: what went wrong in the run, by time.

remus-sitl records every event on ``/events`` (a text log with a level): commands and their
ACKs, STATUSTEXTs, failsafes, fence breaches, bottom contact, parameter sets. ``remus-ground
review`` lists those at ``WARN`` or above below its tables, and ``--fail-on-warnings`` makes
them fail a CI job.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

#: The recorded entity (``sitl.recording``'s ``/events``).
EVENTS_ENTITY = "/events"
#: The text-log levels that count as something gone wrong (rerun's names).
WARNING_LEVELS = frozenset({"WARN", "ERROR", "CRITICAL"})


@dataclass(frozen=True, slots=True, kw_only=True)
class RunEvent:
    """One recorded event: its simulated time (s), text-log level and text."""

    t_s: float
    level: str
    text: str


def warnings_of(events: Sequence[RunEvent]) -> list[RunEvent]:
    """The events at ``WARN`` or above, by time (the recording's order kept for ties)."""
    return sorted((e for e in events if e.level in WARNING_LEVELS), key=lambda e: e.t_s)


def render_warnings(warnings: Sequence[RunEvent]) -> str:
    """The review's lines for them (one line saying there are none)."""
    if not warnings:
        return "warnings and errors: none"
    lines = [f"warnings and errors ({len(warnings)}):"]
    lines += [f"  t={e.t_s:8.1f} s  {e.level:<8}  {e.text}" for e in warnings]
    return "\n".join(lines)
