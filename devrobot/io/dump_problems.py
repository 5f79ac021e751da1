"""The problem report of the yarpdatadumper reader: kinds of problem, counts, first lines.

The reader (:mod:`devrobot.io.dump_reader`) never crashes on bad input and never drops a line
silently: every rejected line or anomaly of one ``data.log`` is counted in a
:class:`ProblemReport` (per kind: count, 1-based line and message of the first occurrence),
and ``strict`` turns the earliest into a :class:`DumpFormatError` ``"file:line: ..."``.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "FLAG_KINDS",
    "PROBLEM_KINDS",
    "REJECT_KINDS",
    "STREAM_KINDS",
    "DumpFormatError",
    "DumpWarning",
    "ProblemReport",
    "note",
]

#: Kinds of problem that remove a line from the parsed arrays.
REJECT_KINDS = ("truncated_line", "wrong_width", "non_numeric", "blank_line")
#: Kinds of anomaly that are counted but whose rows are kept.
FLAG_KINDS = ("seq_duplicate", "seq_decreasing", "time_backwards", "string_leaf")
#: Whole-stream problems.
STREAM_KINDS = ("empty_stream",)
PROBLEM_KINDS = REJECT_KINDS + FLAG_KINDS + STREAM_KINDS


class DumpFormatError(ValueError):
    """A dump file does not follow the yarpdatadumper format (message starts ``file:line:``)."""


class DumpWarning(UserWarning):
    """Something odd but recoverable was found while scanning dump folders."""


def note(message: str, sink: list[str] | None) -> None:
    """Append ``message`` to ``sink``, or warn with :class:`DumpWarning` when ``sink`` is None."""
    if sink is not None:
        sink.append(message)
    else:
        warnings.warn(message, DumpWarning, stacklevel=3)


def _zero_counts() -> dict[str, int]:
    return dict.fromkeys(PROBLEM_KINDS, 0)


@dataclass
class ProblemReport:
    """Counts of rejected lines and anomalies found while parsing one ``data.log``.

    ``first_line`` / ``first_message`` give, per kind, the 1-based line number and a
    ``"expected ..., got ..."`` description of its first occurrence.
    """

    source: str = "<data.log>"
    counts: dict[str, int] = field(default_factory=_zero_counts)
    first_line: dict[str, int] = field(default_factory=dict)
    first_message: dict[str, str] = field(default_factory=dict)
    n_lines: int = 0
    n_accepted: int = 0
    notes: list[str] = field(default_factory=list)
    #: Metadata lines (``Type:``/``Source:``) of an early yarpdatadumper found in data.log.
    n_metadata: int = 0

    def add(self, kind: str, line: int, message: str, count: int = 1) -> None:
        """Record ``count`` occurrences of ``kind``, the earliest of which is at ``line``."""
        if kind not in self.counts:
            raise KeyError(f"unknown problem kind {kind!r}; known: {PROBLEM_KINDS}")
        if count <= 0:
            return
        self.counts[kind] += int(count)
        if kind not in self.first_line or line < self.first_line[kind]:
            self.first_line[kind] = int(line)
            self.first_message[kind] = message

    def __getitem__(self, kind: str) -> int:
        return self.counts[kind]

    @property
    def total_rejected(self) -> int:
        """Lines removed from the parsed arrays."""
        return sum(self.counts[k] for k in REJECT_KINDS)

    @property
    def total_flagged(self) -> int:
        """Anomalies counted on rows that were kept."""
        return sum(self.counts[k] for k in FLAG_KINDS)

    @property
    def ok(self) -> bool:
        """True when nothing at all was found."""
        return not any(self.counts.values())

    def first_problem(self) -> tuple[str, int, str] | None:
        """``(kind, line, message)`` of the earliest problem, or None."""
        seen = [k for k in PROBLEM_KINDS if self.counts[k]]
        if not seen:
            return None
        kind = min(seen, key=lambda k: (self.first_line[k], PROBLEM_KINDS.index(k)))
        return kind, self.first_line[kind], self.first_message[kind]

    def raise_first(self) -> None:
        """Raise :class:`DumpFormatError` ``"<source>:<line>: <message>"`` if anything was found."""
        first = self.first_problem()
        if first is not None:
            _, line, message = first
            raise DumpFormatError(f"{self.source}:{line}: {message}")

    def _describe(self, kinds: Sequence[str]) -> str:
        present = sorted((k for k in kinds if self.counts[k]), key=lambda k: self.first_line[k])
        return ", ".join(
            f"{k} x{self.counts[k]} (first at line {self.first_line[k]})" for k in present
        )

    def summary(self) -> str:
        """One line, e.g. ``data.log: 3 lines rejected: wrong_width x2 (first at line 17), ...``."""
        n = self.total_rejected
        if self.counts["empty_stream"]:
            text = f"{self.source}: empty stream (no messages)"
            if n:
                text += f"; {n} line{'' if n == 1 else 's'} rejected: "
                text += self._describe(REJECT_KINDS)
        else:
            text = f"{self.source}: {n} line{'' if n == 1 else 's'} rejected"
            if n:
                text += ": " + self._describe(REJECT_KINDS)
        m = self.total_flagged
        if m:
            text += f"; {m} anomal{'y' if m == 1 else 'ies'} kept: " + self._describe(FLAG_KINDS)
        return text

    def to_dict(self) -> dict[str, Any]:
        """JSON-able view (all counts, first lines/messages of the kinds seen)."""
        return {
            "source": self.source,
            "counts": dict(self.counts),
            "first_line": dict(self.first_line),
            "first_message": dict(self.first_message),
            "total_rejected": self.total_rejected,
            "total_flagged": self.total_flagged,
            "n_lines": self.n_lines,
            "n_accepted": self.n_accepted,
            "n_metadata": self.n_metadata,
            "notes": list(self.notes),
        }
