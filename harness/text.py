"""Small wording helpers for what users read (tables, verdicts, messages)."""

from __future__ import annotations


def plural(n: int, word: str, many: str | None = None) -> str:
    """``1 cycle``, ``3 cycles``; ``many`` for irregular plurals (``1 was``, ``2 were``)."""
    return f"{n} {word if n == 1 else many or word + 's'}"
