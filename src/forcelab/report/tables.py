"""Tables written as CSV (for other tools) and Markdown (for people)."""

from __future__ import annotations

import csv
from pathlib import Path


def _fmt(v) -> str:
    text = f"{v:.4g}" if isinstance(v, float) else str(v)
    return text.replace("|", "\\|")  # a bare | would split the Markdown cell


def markdown_table(header, rows) -> str:
    lines = ["| " + " | ".join(_fmt(h) for h in header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_fmt(v) for v in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def write_table(stem, header, rows) -> tuple[Path, Path]:
    """Write ``stem.csv`` and ``stem.md``; returns both paths."""
    stem = Path(stem)
    csv_path, md_path = stem.with_suffix(".csv"), stem.with_suffix(".md")
    with open(csv_path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)
    md_path.write_text(markdown_table(header, rows))
    return csv_path, md_path
