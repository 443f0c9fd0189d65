"""Generates :mod:`forcelab.scenarios.index_table`, the light index's table, from the built
catalog: ``python -m forcelab.scenarios.make_index --write`` (after a study or the comparison
adds, renames or re-describes an entry), ``--check`` (exit 1 while the file is stale).

Kept apart from :mod:`forcelab.scenarios.index` because it builds the catalog (every study,
the comparison, the reports: seconds), which imports the index: the index itself must stay
light and import no catalog.
"""

from __future__ import annotations

import re
import sys

from forcelab import comparison
from forcelab.scenarios import catalog, index


def built() -> dict:
    """The table as the catalog builds it (imports every study, the comparison and the
    reports: seconds): what :data:`~forcelab.scenarios.index.TABLE` must hold."""
    return {
        "scenarios": {n: catalog.get(n).summary for n in catalog.names()},
        "pairs": catalog.pair_names(),
        "task_controllers": {t: catalog.task_controllers(t) for t in comparison.task_names()},
        "groups": list(catalog.groups()),
    }


def _literal(text: str, indent: str, width: int = 96) -> str:
    """``text`` as adjacent string literals, one a line, each line within ``width``."""
    chunks, line = [], ""
    for word in re.findall(r"\S+\s*|\s+", text):
        if line and len(indent) + len(repr(line + word)) > width:
            chunks.append(line)
            line = ""
        line += word
    chunks.append(line)
    return "\n".join(indent + repr(c) for c in chunks)


def render(table: dict) -> str:
    """The source text of :data:`~forcelab.scenarios.index.TABLE` holding ``table``: one
    entry a line (a long summary over several), so that a change to the catalog is a readable
    diff."""
    head = ('"""The light index\'s table (:mod:`forcelab.scenarios.index`), generated from the '
            'built catalog by\n``python -m forcelab.scenarios.make_index --write``: do not edit '
            '(tests/test_catalog_index.py\nchecks that it is current)."""\n')
    out = [head, "INDEX = {", '    "scenarios": {']
    for name, summary in table["scenarios"].items():
        out += [f"        {name!r}:", _literal(summary, " " * 12) + ","]
    out += ["    },", '    "pairs": [']
    out += [f"        {n!r}," for n in table["pairs"]]
    out += ["    ],", '    "task_controllers": {']
    for task, controllers in table["task_controllers"].items():
        out += [f"        {task!r}: ["] + [f"            {c!r}," for c in controllers]
        out += ["        ],"]
    out += ["    },", '    "groups": [']
    out += [f"        {g!r}," for g in table["groups"]]
    out += ["    ],", "}", ""]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    """``--write``: regenerate :data:`~forcelab.scenarios.index.TABLE`; ``--check``: exit 1
    (saying so) if it is stale; 2 for other arguments."""
    args = sys.argv[1:] if argv is None else list(argv)
    if args not in (["--write"], ["--check"]):
        print("usage: python -m forcelab.scenarios.make_index --write | --check",
              file=sys.stderr)
        return 2
    text = render(built())
    table = index.TABLE
    current = table.read_text() if table.is_file() else ""
    if args == ["--check"]:
        if text != current:
            print(f"{table} is stale: python -m forcelab.scenarios.make_index --write",
                  file=sys.stderr)
            return 1
        return 0
    if text != current:
        table.write_text(text)
        print(f"wrote {table}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
