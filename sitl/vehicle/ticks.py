"""Periodic work in whole physics steps, phase-locked to k = 0 (so runs repeat exactly)."""

from __future__ import annotations


def next_tick(k: int, every: int) -> int:
    """The first step at or after ``k`` that is a multiple of ``every`` (steps, > 0)."""
    return -(-k // every) * every
