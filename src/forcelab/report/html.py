"""``forcelab-out/index.html``: one self-contained page over what ``reproduce`` wrote.

At the top, the verdict table: every claim of every group, read back from the group's
``claims.csv`` (written by :func:`forcelab.report.claims.write_claims`, whose verdicts the
tests assert): the paper's value, the value measured under each condition and the verdict,
with a link to the doc that explains it. Then one section per group: its departures from the
paper (``departures.json``, one paragraph each, linked to its doc), its tables (the Markdown
files it wrote, as HTML tables) and its figures, by relative path (those of its saved runs
folded in a ``<details>``). Folders that ``compare`` and ``sweep`` wrote into the same place
get a section too. A group that failed (``failures.json``, written by ``reproduce``) is listed
at the top, in the verdict table (its claims "not measured", which ``reproduce`` wrote to its
``claims.csv``) and in the tally, whose line counts every claim (:func:`tally`), and its
section says it did not run, with its one-line reason; the footer says where the files were
made (``provenance.json``). No JavaScript, no network: a browser opens the folder as it is.
"""

from __future__ import annotations

import csv
import html
import io
import json
import os
from pathlib import Path

from forcelab.files import atomic_write_all, text_writer
from forcelab.provenance import one_line
from forcelab.report.claims import FAILS, HOLDS, IMPROVED, NOT_MEASURED, STATES, tally_line
from forcelab.report.claims import HEADER as CLAIMS_HEADER
from forcelab.report.claims import tally as count_states
from forcelab.report.conditions import CONDITIONS

#: Files a section shows in its own way, not as a plain table.
_SPECIAL = {"claims.md", "departures.md"}
_CLASS = {HOLDS: "holds", IMPROVED: "improved", FAILS: "fails", NOT_MEASURED: "unmeasured"}

_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1300px; color: #222;
       padding: 0 1em; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.85em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.5em; text-align: left; vertical-align: top; }
th { background: #eee; }
td.holds { background: #d9f2d9; } td.improved { background: #fff1c2; }
td.fails { background: #f7d4d4; } td.unmeasured { background: #e4e4e4; color: #555; }
.figures { display: grid; grid-template-columns: repeat(auto-fill, minmax(560px, 1fr));
           gap: 0.5em; }
figure { margin: 0; } img { width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.8em; color: #555; }
nav a { margin-right: 1em; }
th.group { background: #dde4ee; font-size: 1.05em; }
table.claims td:first-child { min-width: 18em; }
code { font-size: 0.95em; background: #f3f3f3; padding: 0 0.15em; }
.departure h4 { margin-bottom: 0.2em; } .departure p { margin-top: 0; }
summary { cursor: pointer; font-weight: bold; margin: 0.5em 0; }
.failed { background: #f7d4d4; padding: 0.3em 0.6em; border-left: 4px solid #c33; }
footer { margin-top: 3em; font-size: 0.8em; color: #555; border-top: 1px solid #ccc; }
"""


def _cell(text: str, cls: str = "", tag: str = "td") -> str:
    attr = f' class="{cls}"' if cls else ""
    return f"<{tag}{attr}>{html.escape(text)}</{tag}>"


def _table(head, body_rows, cls: str = "") -> str:
    """``body_rows``: rows of ready ``<td>`` strings."""
    attr = f' class="{cls}"' if cls else ""
    return (f"<table{attr}><tr>" + "".join(_cell(h, tag="th") for h in head) + "</tr>"
            + "".join("<tr>" + "".join(r) + "</tr>" for r in body_rows) + "</table>")


def _md_table(text: str) -> str:
    """A Markdown pipe table (as :func:`~forcelab.report.tables.markdown_table` writes it)
    as an HTML table; headings as headings, other lines as paragraphs."""
    out, rows = [], []

    def flush():
        if rows:
            out.append(_table(rows[0], [[_cell(c) for c in r] for r in rows[1:]]))
            rows.clear()

    for line in text.splitlines():
        if line.startswith("|"):
            if set(line.strip()) <= set("|-: "):        # the header separator
                continue
            rows.append([c.strip().replace("\\|", "|")
                         for c in line.strip().strip("|").split(" | ")])
            continue
        flush()
        if line.startswith("#"):
            out.append(f"<h4>{html.escape(line.lstrip('#').strip())}</h4>")
        elif line.strip():
            out.append(f"<p>{html.escape(line)}</p>")
    flush()
    return "\n".join(out)


def docs_dir() -> Path | None:
    """The project's ``docs/`` beside the source tree (an editable install), or ``None``."""
    d = Path(__file__).resolve().parents[3] / "docs"
    return d if d.is_dir() else None


def _doc_link(doc: str, root: Path) -> str:
    """``doc`` (``docs/x.md#anchor``) as a link relative to the page, where the docs are
    on this machine; else as text."""
    if not doc:
        return ""
    path, _, anchor = doc.partition("#")
    docs = docs_dir()
    if docs is None or not (docs.parent / path).is_file():
        return html.escape(doc)
    href = os.path.relpath(docs.parent / path, root).replace(os.sep, "/")
    href += f"#{anchor}" if anchor else ""
    return f'<a href="{html.escape(href)}">{html.escape(path)}</a>'


def verdict_rows(out_dir) -> list[dict]:
    """Every ``<group>/claims.csv`` row under ``out_dir`` as a dict, with its ``group``; a
    file that is not a claims table (:data:`~forcelab.report.claims.HEADER`, verdicts among
    :data:`~forcelab.report.claims.STATES`) is refused by name."""
    rows = []
    for path in sorted(Path(out_dir).glob("*/claims.csv")):
        with path.open(newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            missing = [c for c in CLAIMS_HEADER if c not in (reader.fieldnames or ())]
            if missing:
                raise ValueError(f"{path}: not a claims table (no column {missing[0]!r})")
            got = [{"group": path.parent.name, **r} for r in reader]
        for r in got:
            bad = [r[f"{c}: verdict"] for c, _, _ in CONDITIONS
                   if r[f"{c}: verdict"] not in ("", *STATES)]
            if bad:
                raise ValueError(f"{path}: claim {r['id']}: not a verdict: {bad[0]!r} "
                                 f"(expected one of {', '.join(STATES)})")
        rows += got
    return rows


def _verdict_cell(measured: str, verdict: str) -> str:
    if not verdict:
        return _cell(measured or "not judged", "")
    if verdict == NOT_MEASURED:
        return f'<td class="{_CLASS[verdict]}"><b>{html.escape(verdict)}</b></td>'
    faithful, _, improved = measured.partition("; improved: ")
    text = html.escape(faithful) + (f"<br><i>improved:</i> {html.escape(improved)}"
                                    if improved else "")
    return f'<td class="{_CLASS.get(verdict, "")}"><b>{html.escape(verdict)}</b><br>{text}</td>'


def descriptions(root: Path) -> dict[str, str]:
    """``{group: description}`` from the ``## name: description`` headings of the folder's
    ``summary.md`` (what ``reproduce`` wrote); empty without one."""
    path = root / "summary.md"
    if not path.is_file():
        return {}
    out = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("## ") and ": " in line:
            name, _, text = line[3:].partition(": ")
            out[name.strip()] = text.strip()
    return out


def _group_order(rows, groups) -> list[str]:
    """Groups with claims in the order of their first claim id (the studies name Paper A's
    claims ``A-…``, B's ``B-…``, …), then the others by name."""
    first = {}
    for r in rows:
        first[r["group"]] = min(first.get(r["group"], r["id"]), r["id"])
    return sorted(first, key=first.get) + sorted(g for g in groups if g not in first)


def _verdict_table(rows, order, about, root: Path, failed=None) -> str:
    head = ["claim", "paper's value", "unit", *(label for label, _, _ in CONDITIONS), "doc"]
    body = []
    failed = failed or {}
    for g in order:
        mine = [r for r in rows if r["group"] == g]
        if not mine:
            continue
        title = f'<a href="#{html.escape(g)}">{html.escape(g)}</a>'
        if about.get(g):
            title += f" — {html.escape(about[g])}"
        if g in failed:
            title += (f'<div class="failed"><b>did not run</b>: <code>{html.escape(failed[g])}'
                      "</code></div>")
        body.append([f'<th colspan="{len(head)}" class="group">{title}</th>'])
        for r in mine:
            cells = [_cell(r["claim"]), _cell(r["paper"]), _cell(r["unit"])]
            cells += [_verdict_cell(r[f"{label}: measured"], r[f"{label}: verdict"])
                      for label, _, _ in CONDITIONS]
            cells.append(f"<td>{_doc_link(r['doc'], root)}</td>")
            body.append(cells)
    return _table(head, body, "claims")


def _tally_label(rows) -> str:
    """The condition the tally counts: the first one judged (the exact model, unless
    ``reproduce --plant mujoco`` or ``mujoco-native`` wrote only its column)."""
    return next((c for c, _, _ in CONDITIONS if any(r[f"{c}: verdict"] for r in rows)),
                CONDITIONS[0][0])


def _counts(rows, label: str) -> dict[str, int]:
    """``{state: count}`` of ``rows``' verdicts under ``label``; a row that condition does
    not judge counts as not measured (every claim is counted once)."""
    return count_states(r[f"{label}: verdict"] or NOT_MEASURED for r in rows)


def tally(root, groups=None) -> str:
    """The claims of ``root``'s groups (only ``groups``, where given) counted as the page
    counts them, as one line: ``"42 claims: 30 hold, ..., 3 not measured (exact model)"``;
    empty where no group has a ``claims.csv``."""
    rows = [r for r in verdict_rows(root) if groups is None or r["group"] in groups]
    if not rows:
        return ""
    label = _tally_label(rows)
    return f"{tally_line(_counts(rows, label))} ({label})"


def _tally(rows, order, failed=None) -> str:
    """Verdicts counted per group under :func:`_tally_label`'s condition, not measured ones
    included; a failed group with no claims has its row too ("did not run"), and the total
    line above says it all at once."""
    label = _tally_label(rows)
    failed = failed or {}
    body = []
    for g in order:
        mine = [r for r in rows if r["group"] == g]
        if not mine and g not in failed:
            continue
        got = _counts(mine, label)
        name = f'<a href="#{html.escape(g)}">{html.escape(g)}</a>'
        if g in failed:
            name += ' <b class="failed">did not run</b>'
        body.append([f"<td>{name}</td>", _cell(str(len(mine)))]
                    + [_cell(str(got[v]), _CLASS[v] if got[v] else "") for v in STATES])
    total = f"{tally_line(_counts(rows, label))} ({label})."
    return (f'<p class="tally"><b>{html.escape(total)}</b></p>'
            + _table(["group", "claims", *(f"{v} ({label})" for v in STATES)], body))


def _prose(text: str) -> str:
    """Plain text with ``code`` spans, as HTML."""
    parts = html.escape(text).split("`")
    return "".join(f"<code>{p}</code>" if i % 2 else p for i, p in enumerate(parts))


def _departures(group_dir: Path, root: Path) -> str:
    path = group_dir / "departures.json"
    if not path.is_file():
        return ""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        items = [(i["title"], i["text"], i["anchor"]) for i in data["departures"]]
        doc = str(data["doc"])
    except (ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{path}: not a departures file ({type(exc).__name__}: {exc})") from None
    parts = ["<h3>Departures from the paper</h3>"]
    for title, text, anchor in items:
        link = _doc_link(f"{doc}#{anchor}", root)
        parts.append(f'<div class="departure"><h4>{_prose(title)}</h4>'
                     f"<p>{_prose(text)} ({link})</p></div>")
    return "\n".join(parts)


def failures(root: Path) -> dict[str, str]:
    """``{group: one-line reason}`` of the groups that failed, from ``failures.json`` (what
    ``reproduce`` writes when a group fails); empty without one, a damaged one refused by
    name."""
    path = Path(root) / "failures.json"
    if not path.is_file():
        return {}
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        return {str(f["group"]): str(f["reason"]) for f in data["failed"]}
    except (ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{path}: not a failures file ({type(exc).__name__}: {exc})") from None


def _failed_list(failed: dict[str, str]) -> str:
    if not failed:
        return ""
    items = "".join(f'<li><a href="#{html.escape(g)}">{html.escape(g)}</a>: '
                    f"<code>{html.escape(why)}</code></li>" for g, why in failed.items())
    return (f'<div class="failed"><b>{len(failed)} group(s) failed</b>; the others are '
            f"complete:<ul>{items}</ul></div>")


def provenance_line(root: Path) -> str:
    """Where the folder's files were made, from its ``provenance.json`` (what ``reproduce``
    wrote; not this process, which may be another machine): one line, or ``unknown`` with
    the reason."""
    path = Path(root) / "provenance.json"
    if not path.is_file():
        return "unknown (no provenance.json in the folder)"
    try:
        return one_line(json.loads(path.read_text(encoding="utf-8")))
    except (ValueError, KeyError, TypeError, AttributeError) as exc:
        return f"unknown (provenance.json unreadable: {type(exc).__name__})"


def _section(group_dir: Path, root: Path, about: str = "", failed: str = "") -> str:
    """A group's section; that of a group that failed says so first, with its reason, and
    folds away what its folder holds (what it wrote before it failed, or an earlier run)."""
    name = group_dir.name
    title = html.escape(name) + (" (did not run)" if failed else "")
    head = [f'<h2 id="{html.escape(name)}">{title}</h2>',
            f"<p>{html.escape(about)}</p>" if about else ""]
    body = _section_body(group_dir, root)
    if not failed:
        return "\n".join(p for p in [*head, body] if p)
    note = (f'<p class="failed"><b>did not run</b>: <code>{html.escape(failed)}</code>. Its '
            "claims are listed above as not measured, unless it judged them before it "
            "failed.</p>")
    fold = (f"<details><summary>What its folder holds (written before it failed, or by an "
            f"earlier run)</summary>{body}</details>") if body else ""
    return "\n".join(p for p in [*head, note, fold] if p)


def _section_body(group_dir: Path, root: Path) -> str:
    """A group's departures, tables and figures."""
    parts = [_departures(group_dir, root)]
    tables = sorted((p for p in group_dir.rglob("*.md") if p.is_file()),  # not a folder x.md
                    key=lambda p: (p.stem == "conditions", str(p)))
    for md in tables:
        if md.name in _SPECIAL and md.parent == group_dir:
            continue
        parts.append(f"<h3>{html.escape(md.relative_to(group_dir).with_suffix('').as_posix())}"
                     "</h3>")
        parts.append(_md_table(md.read_text(encoding="utf-8")))
    # the group's own figures shown; the figures of saved runs (a folder with a meta.json)
    # folded away
    pngs = sorted(p for p in group_dir.rglob("*.png") if p.is_file())
    runs = [p for p in pngs if (p.parent / "meta.json").is_file()]
    own = [p for p in pngs if p not in runs]
    if own:
        parts.append("<h3>Figures</h3>" + _figures(own, root))
    if runs:
        parts.append(f"<details><summary>Figures of the saved runs ({len(runs)})</summary>"
                     + _figures(runs, root) + "</details>")
    return "\n".join(p for p in parts if p)


def _figures(paths, root: Path) -> str:
    cells = []
    for png in paths:
        rel = png.relative_to(root).as_posix()
        cells.append(f'<figure><img src="{html.escape(rel)}" alt="{html.escape(rel)}">'
                     f"<figcaption>{html.escape(rel)}</figcaption></figure>")
    return '<div class="figures">' + "".join(cells) + "</div>"


_INTRO = (
    "Each row is one claim of a paper (SPEC.md and the paper's page in docs/) or one of "
    "forcelab's own targets, judged on the plant's true signals under the exact model (the "
    "paper's setting), under the realistic mismatch (the controller's model, environment and "
    "drive off by the amounts its doc names, noisy sensors), and under that mismatch on "
    "MuJoCo. <b>holds</b>: the faithful method meets it; <b>holds for the improved variant"
    "</b>: only forcelab's named improvement does (the doc says why); <b>does not hold</b>: "
    "neither does. The verdicts are computed by forcelab.report.claims.judge, the function "
    "the tests assert them with.")


def write_index(out_dir, title: str = "forcelab reproduction") -> Path:
    """Write ``out_dir/index.html`` from the folders ``reproduce`` (and ``compare``,
    ``sweep``) wrote there, and ``out_dir/claims.csv``, the verdict table for other tools
    (a ``group`` column, then :data:`~forcelab.report.claims.HEADER`); returns the page's
    path. Rebuilds from files only: nothing is run."""
    root = Path(out_dir)
    if not root.is_dir():
        raise ValueError(f"no reproduce output in {root} (not a folder)")
    folders = {p.name: p for p in root.iterdir() if p.is_dir()
               and (any(p.rglob("*.md")) or any(p.rglob("*.png")))}
    rows = verdict_rows(root)
    failed = failures(root)
    order = _group_order(rows, set(folders) | set(failed))
    shown = [g for g in order if g in folders or g in failed]
    about = descriptions(root)
    nav = " ".join(f'<a href="#{html.escape(g)}">{html.escape(g)}'
                   f'{" (failed)" if g in failed else ""}</a>' for g in shown)
    claims = ([_tally(rows, order, failed), _verdict_table(rows, order, about, root, failed)]
              if rows else ["<p>No claims tables (claims.csv) found.</p>"])
    page = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>", f"<nav>{nav}</nav>", _failed_list(failed),
        "<h2>Claims and verdicts (true signals)</h2>", f"<p>{_INTRO}</p>", *claims,
        *(_section(root / g, root, about.get(g, ""), failed.get(g, "")) for g in shown),
        f"<footer><p>Provenance: {html.escape(provenance_line(root))}</p></footer>",
        "</body></html>"]
    path = root / "index.html"
    atomic_write_all([(root / "claims.csv", text_writer(_claims_csv(rows, order))),
                      (path, text_writer("\n".join(page)))])
    return path


def _claims_csv(rows, order) -> str:
    """Every group's claims in one table, in the page's order, for other tools."""
    buf = io.StringIO(newline="")
    w = csv.writer(buf)
    w.writerow(["group", *CLAIMS_HEADER])
    for g in order:
        w.writerows([g, *(r[c] for c in CLAIMS_HEADER)] for r in rows if r["group"] == g)
    return buf.getvalue()
