"""The report page: ``index.html`` over a reproduce folder, its verdicts, and a real browser."""

import csv
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

import forcelab
from forcelab.report.conditions import bound, verdict
from forcelab.report.html import verdict_rows, write_index
from forcelab.scenarios import reproduce


class _Page(HTMLParser):
    """Collects ``<img src>``, the verdict cells and checks that table tags balance."""

    VOID = {"meta", "img", "br", "hr", "link", "input"}

    def __init__(self):
        super().__init__()
        self.images, self.stack, self.cells, self.errors = [], [], [], []
        self._in_td = False

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.images.append(dict(attrs)["src"])
        if tag not in self.VOID:
            self.stack.append(tag)
        self._in_td = tag == "td"

    def handle_endtag(self, tag):
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes {self.stack[-1:] or 'nothing'}")
        else:
            self.stack.pop()
        self._in_td = False

    def handle_data(self, data):
        if self._in_td:
            self.cells.append(data)


@pytest.mark.parametrize("paper, measured, expected", [
    ("< 0.01", 0.005, "holds"), ("< 0.01", "8.1e-05", "holds"), ("< 0.01", 0.02, "does not hold"),
    ("<= 0.56 (sat)", 0.56, "holds"), ("≤ 10 % (our target)", "47.6", "does not hold"),
    ("≥ 2", 2.5, "holds"), ("< 0.01", "diverged at 0.02 s", "does not hold"),
    ("converges", 1.0, ""), ("", 3.0, ""), ("< 1", "nan", ""), ("< 1", "", "")])
def test_verdict_judges_a_measured_value_against_the_claims_bound(paper, measured, expected):
    assert verdict(paper, measured) == expected


def test_bound_reads_the_claims_as_the_studies_state_them():
    assert bound("< 0.01") == ("<", 0.01)
    assert bound("<= 0.028 (sat)") == ("<=", 0.028)
    assert bound("≤ 2° (our target)") == ("≤", 2.0)
    assert bound("decreases") is None


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    reproduce("baseline", out)
    claims = out / "claims"                     # a group with a bounded claim of each verdict
    claims.mkdir()
    with (claims / "conditions.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["scenario", "metric", "unit", "paper", "exact model", "realistic",
                    "realistic, MuJoCo"])
        w.writerow(["x/a", "force error", "N", "< 0.01", "0.004", "0.2", "diverged at 1 s"])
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


def test_every_bounded_claim_has_its_verdict_on_the_page(page):
    out, path = page
    rows = verdict_rows(out)
    assert {r[0] for r in rows} == {"baseline", "claims"}
    cells = _Page()
    cells.feed(path.read_text(encoding="utf-8"))
    text = " ".join(cells.cells)
    assert "0.004 (holds)" in text and "0.2 (does not hold)" in text
    assert "diverged at 1 s (does not hold)" in text
    for r in rows:
        for value in r[5:]:
            v = verdict(r[4], value)
            assert (v == "") == (bound(r[4]) is None or value in ("", "nan")), r


def test_report_rebuilds_the_page_from_files_and_refuses_a_missing_folder(page, tmp_path):
    from typer.testing import CliRunner

    from forcelab.cli import app

    out, path = page
    path.unlink()
    res = CliRunner().invoke(app, ["report", str(out)])
    assert res.exit_code == 0, res.output
    assert path.is_file()
    assert CliRunner().invoke(app, ["report", str(tmp_path / "nope")]).exit_code == 2


def test_the_arms_claims_on_the_page_are_the_tests_verdicts():
    """The verdict the page shows for a real-arms claim is :func:`verdict` of its bound on the
    measured value; here the same call decides the test (exact model, 4 s)."""
    from forcelab.studies.arms.report import KEYS

    key = next(k for k in KEYS if k.scenario == "panda-press/parallel")
    res = forcelab.run(key.scenario, {"sim.duration": 4.0})
    for label, (fn, unit, paper) in key.metrics.items():
        assert verdict(paper, fn(res, None)) == "holds", (label, fn(res, None))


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
