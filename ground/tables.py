"""Plain-text tables for the CLI's reports (review, campaign summaries)."""

from __future__ import annotations

from collections.abc import Collection, Sequence


def text_table(rows: Sequence[Sequence[str]], *, left: Collection[int] = (0,)) -> list[str]:
    """Lines of a table: the first row is the header, underlined; columns two spaces apart.

    Args:
        rows: The header, then the rows (cells as text, the same count in each).
        left: The columns aligned left (the others right: numbers).
    """
    widths = [max(len(r[c]) for r in rows) for c in range(len(rows[0]))]
    lines = ["  ".join(cell.ljust(w) if c in left else cell.rjust(w)
                       for c, (cell, w) in enumerate(zip(row, widths, strict=True)))
             for row in rows]  # fmt: skip
    lines.insert(1, "-" * len(lines[0]))
    return lines
