"""The report page: ``index.html`` over a reproduce folder, its verdicts, and a real browser."""

import csv
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from forcelab.report.claims import FAILS, HOLDS, IMPROVED, VERDICTS, Claim, below, write_claims
from forcelab.report.claims import HEADER as CLAIMS_HEADER
from forcelab.report.conditions import RunCache
from forcelab.report.departures import write_departures
from forcelab.report.html import verdict_rows, write_index
from forcelab.scenarios import reproduce
from forcelab.sim.simulate import SimulationDiverged


class _Page(HTMLParser):
    """Collects ``<img src>``, the verdict cells and checks that table tags balance."""

    VOID = {"meta", "img", "br", "hr", "link", "input"}

    def __init__(self):
        super().__init__()
        self.images, self.stack, self.cells, self.errors = [], [], [], []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.images.append(dict(attrs)["src"])
        if tag not in self.VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes {self.stack[-1:] or 'nothing'}")
        else:
            self.stack.pop()

    def handle_data(self, data):
        if "td" in self.stack:
            self.cells.append(data)


def _measure(results):
    return results[0]


class _Value(float):
    """A stand-in result: the measure returns it."""


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    # the page's structure and its images are the point, not the runs' length: 2 s each
    # (the metrics start at 1 s; 10 s by default)
    reproduce("baseline", out, overrides={"sim.duration": 2.0})
    group = out / "claims"         # a group with a claim of each verdict, written as reproduce does
    known = {("x/a", "model"): _Value(0.5), ("x/a-realistic", "model"): _Value(2.0),
             ("x/b", "model"): _Value(3.0), ("x/b-improved", "model"): _Value(0.1),
             ("x/a-realistic", "mujoco"): SimulationDiverged("boom", None, 1.0),
             ("x/a-realistic", "mujoco-native"): _Value(0.25)}
    runs = RunCache(dict.fromkeys(["x/a", "x/a-realistic", "x/b", "x/b-improved"]), known=known)
    claims = [Claim("x-holds", "a holds", "< 1", "N", ("x/a",), _measure, below(1.0),
                    doc="docs/architecture.md"),
              Claim("x-fails", "b fails", "< 1", "N", ("x/b",), _measure, below(1.0),
                    expected=FAILS),
              Claim("x-improved", "b improved", "< 1", "N", ("x/b",), _measure, below(1.0),
                    improved=("x/b-improved",), expected=IMPROVED)]
    write_claims(group, claims, runs)
    write_departures(group, "docs/architecture.md",
                     (("A reading", "What the paper leaves open & what we chose.", "layout"),))
    return out, write_index(out)


def test_the_page_is_well_formed_and_every_image_exists(page):
    out, path = page
    text = path.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>") and "<script" not in text and "http" not in text
    parser = _Page()
    parser.feed(text)
    assert not parser.errors and parser.stack == [], (parser.errors, parser.stack)
    assert parser.images, "the page shows the reproduce figures"
    for src in parser.images:
        assert (out / src).is_file(), src
    assert len(parser.images) == len(list(out.rglob("*.png")))
    # the saved runs' standard figures (baseline's) are folded, the group's own shown
    assert text.count("<details>") == 1 and "Figures of the saved runs (2)" in text


def test_every_claim_has_its_verdict_on_the_page(page):
    out, path = page
    rows = verdict_rows(out)
    assert [r["id"] for r in rows] == ["x-holds", "x-fails", "x-improved"]
    parser = _Page()
    parser.feed(path.read_text(encoding="utf-8"))
    text = " ".join(parser.cells)
    for r in rows:
        assert r["exact model: verdict"] in VERDICTS, r
    assert [r["exact model: verdict"] for r in rows] == [HOLDS, FAILS, IMPROVED]
    for verdict in VERDICTS:
        assert verdict in text
    assert "x/a-realistic diverged at 1.00 s" in text
    assert "realistic, MuJoCo contact" in path.read_text(encoding="utf-8") and [
        r["realistic, MuJoCo contact: verdict"] for r in rows] == [HOLDS, "", ""]
    assert re.search(r"\b3 improved: +0\.1\b", text)      # faithful, then the improved variant
    with (out / "claims.csv").open(newline="", encoding="utf-8") as fh:   # for other tools
        table = list(csv.DictReader(fh))
    assert [(r["group"], r["id"], r["exact model: verdict"]) for r in table] == [
        ("claims", r["id"], r["exact model: verdict"]) for r in rows]


def test_departures_are_shown_with_a_link_to_their_doc(page):
    out, path = page
    text = path.read_text(encoding="utf-8")
    assert "<h4>A reading</h4>" in text and "What the paper leaves open &amp; what we chose." in text
    href = re.search(r'href="([^"]*architecture\.md)#layout"', text).group(1)
    assert (out / href).resolve() == (Path(__file__).parents[1] / "docs/architecture.md")


def test_report_rebuilds_the_page_from_files_and_refuses_a_missing_folder(page, tmp_path):
    from typer.testing import CliRunner

    from forcelab.cli import app

    out, path = page
    path.unlink()
    res = CliRunner().invoke(app, ["report", str(out)])
    assert res.exit_code == 0, res.output
    assert path.is_file()
    assert CliRunner().invoke(app, ["report", str(tmp_path / "nope")]).exit_code == 2


def test_chromium_renders_a_page_that_is_not_blank(page, tmp_path):
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        pytest.skip("Debian's chromium is not installed here (apt-get install chromium); "
                    "the page was checked by the HTML tests above only")
    _, path = page
    shot = tmp_path / "page.png"
    subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu",
                    f"--screenshot={shot}", "--window-size=1280,1600", path.as_uri()],
                   capture_output=True, timeout=120, check=False)
    assert shot.is_file() and shot.stat().st_size > 10_000
    from matplotlib.image import imread

    pixels = imread(shot)[..., :3]
    assert pixels.std() > 0.05            # text, tables and figures, not a blank page
    assert (pixels < 0.5).mean() > 0.01   # dark ink on the page
    assert np.isfinite(pixels).all()


def _anchors(doc: Path) -> set[str]:
    """GitHub's heading anchors of a Markdown file (repeated headings get -1, -2, ...)."""
    seen, out = {}, set()
    for line in doc.read_text(encoding="utf-8").splitlines():
        if not line.startswith("#"):
            continue
        slug = re.sub(r"[^\w\- ]", "", line.lstrip("#").strip().lower()).replace(" ", "-")
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        out.add(slug if n == 0 else f"{slug}-{n}")
    return out


def _study_modules(name: str):
    import importlib

    return [importlib.import_module(f"forcelab.studies.{s}.{name}")
            for s in ("du_zhu", "zhou", "robust_hybrid", "huang")]


def test_every_departure_and_claim_links_to_a_heading_that_exists():
    root = Path(__file__).parents[1]
    for dep in _study_modules("departures"):
        anchors = _anchors(root / dep.DOC)
        assert 4 <= len(dep.DEPARTURES), dep.DOC
        for title, text, anchor in dep.DEPARTURES:
            assert anchor in anchors, (dep.DOC, title, anchor)
            assert len(text) > 80 and "\n" not in text, title
    for rep in _study_modules("report"):
        for claim in rep.CLAIMS:
            path, _, anchor = claim.doc.partition("#")
            assert (root / path).is_file(), claim.id
            assert not anchor or anchor in _anchors(root / path), (claim.id, anchor)


def test_compare_into_the_same_folder_adds_its_table_and_plot_to_the_page(page):
    from typer.testing import CliRunner

    from forcelab.cli import app

    out, path = page
    res = CliRunner().invoke(app, ["compare", "--tasks", "wall-slide-2dof", "--controllers",
                                   "impedance", "--duration", "0.2", "--out",
                                   str(out / "compare")])
    assert res.exit_code == 0, res.output
    assert "updated" in res.output
    text = path.read_text(encoding="utf-8")
    assert '<h2 id="compare">' in text and 'src="compare/overlay-wall-slide-2dof.png"' in text


def _csv_text(rows) -> str:
    import io

    buf = io.StringIO()
    csv.writer(buf).writerows(rows)
    return buf.getvalue()


@pytest.mark.parametrize("name, text, match", [
    ("claims.csv", "id,claim\nx,y\n", "not a claims table"),
    ("claims.csv", _csv_text([CLAIMS_HEADER, ["X-1", "c", "p", "u", "d", "1", "maybe",
                                              *[""] * 6]]),
     "claim X-1: not a verdict: 'maybe'"),
    ("departures.json", "{not json", "not a departures file"),
    ("departures.json", '{"doc": "docs/x.md", "departures": [{"title": "t"}]}',
     "not a departures file")])
def test_report_refuses_a_damaged_file_by_name_and_keeps_the_old_page(tmp_path, name, text,
                                                                      match):
    from typer.testing import CliRunner

    from forcelab.cli import app

    (tmp_path / "g").mkdir()
    (tmp_path / "g" / "t.md").write_text("| a |\n|---|\n| 1 |\n")
    old = write_index(tmp_path).read_text(encoding="utf-8")
    (tmp_path / "g" / name).write_text(text)
    res = CliRunner().invoke(app, ["report", str(tmp_path)])
    assert res.exit_code == 2 and match in res.output and name in res.output, res.output
    assert (tmp_path / "index.html").read_text(encoding="utf-8") == old


def test_a_folder_named_like_a_table_is_not_read_as_one(tmp_path):
    """``report`` over a folder holding a directory ``x.md`` (or ``y.png``) skips it: it was
    an ``IsADirectoryError``, exit 1 ("a bug")."""
    from forcelab.report.tables import write_table

    write_table(tmp_path / "g" / "metrics", ["x"], [[1.0]])
    (tmp_path / "g" / "notes.md").mkdir()
    (tmp_path / "g" / "fig.png").mkdir()
    page = write_index(tmp_path).read_text()
    assert "<h3>metrics</h3>" in page and "notes" not in page and "fig.png" not in page
