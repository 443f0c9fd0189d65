"""``forcelab-out/index.html``: one self-contained page over what ``reproduce`` wrote.

At the top, the verdict table: every headline claim of every group (its ``conditions.csv``,
written by :func:`forcelab.report.conditions.conditions_table`), the paper's value, the
measured value under each condition and the verdict of :func:`~forcelab.report.conditions.
verdict` (the one function that judges a claim against its bound). Then one section per
group: its tables (the Markdown files it wrote, as HTML tables) and its figures, by relative
path. No JavaScript, no network: a browser opens the folder as it is.
"""

from __future__ import annotations

import csv
import html
from pathlib import Path

from forcelab.files import atomic_write_text
from forcelab.report.conditions import CONDITIONS, verdict

_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1200px; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.85em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.5em; text-align: left; }
th { background: #eee; }
td.holds { background: #d9f2d9; } td.fails { background: #f7d4d4; }
img { max-width: 100%; border: 1px solid #ddd; margin: 0.5em 0; }
nav a { margin-right: 1em; }
"""


def _cell(text: str, cls: str = "") -> str:
    attr = f' class="{cls}"' if cls else ""
    return f"<td{attr}>{html.escape(text)}</td>"


def _md_table(text: str) -> str:
    """A Markdown pipe table (as :func:`~forcelab.report.tables.markdown_table` writes it)
    as an HTML table; other lines as paragraphs."""
    out, rows = [], []

    def flush():
        if rows:
            head, body = rows[0], rows[1:]
            out.append("<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head)
                       + "</tr>" + "".join("<tr>" + "".join(_cell(c) for c in r) + "</tr>"
                                           for r in body) + "</table>")
            rows.clear()

    for line in text.splitlines():
        if line.startswith("|"):
            if set(line.strip()) <= set("|-: "):        # the header separator
                continue
            cells = [c.strip().replace("\\|", "|") for c in line.strip().strip("|").split(" | ")]
            rows.append(cells)
            continue
        flush()
        if line.strip() and not line.startswith("#"):
            out.append(f"<p>{html.escape(line)}</p>")
        elif line.startswith("#"):
            out.append(f"<h4>{html.escape(line.lstrip('#').strip())}</h4>")
    flush()
    return "\n".join(out)


def verdict_rows(out_dir) -> list[list[str]]:
    """``[group, scenario, metric, unit, paper, (value, verdict) per condition...]`` from
    every ``<group>/conditions.csv`` under ``out_dir``."""
    rows = []
    for path in sorted(Path(out_dir).glob("*/conditions.csv")):
        with path.open(newline="", encoding="utf-8") as fh:
            for r in csv.DictReader(fh):
                values = [r.get(label, "") for label, _, _ in CONDITIONS]
                rows.append([path.parent.name, r["scenario"], r["metric"], r["unit"],
                             r["paper"], *values])
    return rows


def _verdict_table(rows) -> str:
    head = ["group", "scenario", "claim", "unit", "paper / bound",
            *(label for label, _, _ in CONDITIONS)]
    body = []
    for r in rows:
        cells = [_cell(c) for c in r[:5]]
        for value in r[5:]:
            v = verdict(r[4], value)
            cls = {"holds": "holds", "does not hold": "fails"}.get(v, "")
            shown = _short(value) + (f" ({v})" if v else "")
            cells.append(_cell(shown, cls))
        body.append("<tr>" + "".join(cells) + "</tr>")
    return ("<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>"
            + "".join(body) + "</table>")


def _short(value: str) -> str:
    try:
        return f"{float(value):.4g}"
    except ValueError:
        return value


def _section(group_dir: Path, root: Path) -> str:
    name = group_dir.name
    parts = [f'<h2 id="{html.escape(name)}">{html.escape(name)}</h2>']
    for md in sorted(group_dir.glob("*.md")):
        parts.append(f"<h3>{html.escape(md.stem)}</h3>")
        parts.append(_md_table(md.read_text(encoding="utf-8")))
    for png in sorted(group_dir.rglob("*.png")):
        rel = png.relative_to(root).as_posix()
        parts.append(f'<figure><img src="{html.escape(rel)}" alt="{html.escape(rel)}">'
                     f"<figcaption>{html.escape(rel)}</figcaption></figure>")
    return "\n".join(parts)


def write_index(out_dir, title: str = "forcelab reproduction") -> Path:
    """Write ``out_dir/index.html`` from the folders ``reproduce`` (and ``compare``,
    ``sweep``) wrote there; returns its path. Rebuilds from files only: nothing is run."""
    root = Path(out_dir)
    if not root.is_dir():
        raise ValueError(f"no reproduce output in {root} (not a folder)")
    groups = sorted(p for p in root.iterdir() if p.is_dir()
                    and (any(p.glob("*.md")) or any(p.rglob("*.png"))))
    rows = verdict_rows(root)
    nav = " ".join(f'<a href="#{html.escape(g.name)}">{html.escape(g.name)}</a>'
                   for g in groups)
    page = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>", f"<nav>{nav}</nav>",
        "<h2>Claims and verdicts (true signals)</h2>",
        "<p>Each row is a headline result of a group's <code>conditions.csv</code>: the "
        "paper's value or bound, and what forcelab measured with the exact model, under the "
        "realistic mismatch and on MuJoCo. The verdict compares the measured value with the "
        "bound (forcelab.report.conditions.verdict); a row without a bound has none.</p>",
        _verdict_table(rows) if rows else "<p>No conditions tables found.</p>",
        *(_section(g, root) for g in groups), "</body></html>"]
    path = root / "index.html"
    atomic_write_text(path, "\n".join(page))
    return path
