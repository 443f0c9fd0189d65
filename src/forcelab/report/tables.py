"""Tables written as CSV (for other tools) and Markdown (for people)."""

from __future__ import annotations

import csv
import dataclasses
import io
from pathlib import Path

from forcelab.files import atomic_write_all, text_writer


def _fmt(v) -> str:
    text = f"{v:.4g}" if isinstance(v, float) else str(v)
    return text.replace("|", "\\|")  # a bare | would split the Markdown cell


def markdown_table(header, rows) -> str:
    lines = ["| " + " | ".join(_fmt(h) for h in header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_fmt(v) for v in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def write_table(stem, header, rows, preamble: str = "") -> tuple[Path, Path]:
    """Write ``stem.csv`` and ``stem.md`` (``preamble`` before the Markdown table), both
    whole or neither (:func:`~forcelab.files.atomic_write_all`), creating the folder;
    returns both paths."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    csv_path, md_path = stem.with_suffix(".csv"), stem.with_suffix(".md")
    buf = io.StringIO(newline="")
    w = csv.writer(buf)
    w.writerow(header)
    w.writerows(rows)
    atomic_write_all([(csv_path, text_writer(buf.getvalue())),
                      (md_path, text_writer(preamble + markdown_table(header, rows)))])
    return csv_path, md_path


def records(rows) -> tuple[list[str], list[tuple]]:
    """``(header, rows)`` of a sequence of dataclass instances: field names, field values."""
    rows = list(rows)
    header = [f.name for f in dataclasses.fields(rows[0])] if rows else []
    return header, [dataclasses.astuple(r) for r in rows]


def write_records(stem, rows, preamble: str = "") -> tuple[Path, Path]:
    """:func:`write_table` of dataclass rows, one column per field."""
    return write_table(stem, *records(rows), preamble=preamble)
