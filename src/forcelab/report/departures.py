"""Where a reproduction departs from its paper: one paragraph each, linked to its doc.

A study keeps its departures as ``(title, paragraph, anchor)`` triples beside the doc that
explains them in full; ``reproduce`` writes them to ``departures.json`` (read back by the
report page, :mod:`forcelab.report.html`) and ``departures.md`` (for people).
"""

from __future__ import annotations

import json
from pathlib import Path

from forcelab.files import atomic_write_all, text_writer


def write_departures(out_dir, doc: str, departures) -> tuple[Path, Path]:
    """Write ``departures.json`` and ``departures.md`` into ``out_dir``; ``doc`` is the
    page of ``docs/`` (``docs/zhou.md``) whose headings the anchors name."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    items = [{"title": t, "text": p, "anchor": a} for t, p, a in departures]
    md = "".join(f"### {i['title']}\n\n{i['text']} ({doc}#{i['anchor']})\n\n" for i in items)
    paths = out / "departures.json", out / "departures.md"
    atomic_write_all([(paths[0], text_writer(json.dumps({"doc": doc, "departures": items},
                                                        indent=1, ensure_ascii=False))),
                      (paths[1], text_writer(md))])
    return paths
