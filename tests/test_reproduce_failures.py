"""``reproduce`` finishes what it can: a group that fails does not stop the others, serially
or in worker processes; summary.md, failures.json and the page name it with its one-line
reason, list its claims as not measured and count them in the tally; the CLI exits 5; Ctrl-C
still stops at once."""

import csv
import json
import os
import signal
import threading
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

import forcelab
from forcelab.cli import app
from forcelab.metrics import summary
from forcelab.report.claims import HEADER, HOLDS, NOT_MEASURED, Claim, below
from forcelab.report.conditions import CONDITIONS
from forcelab.report.html import write_index
from forcelab.report.tables import write_table
from forcelab.scenario import Group
from forcelab.scenarios import catalog
from forcelab.scenarios.catalog import ReproduceFailed
from forcelab.sim.simulate import SimulationDiverged

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"),
                                reason="the pool's workers inherit the groups")


def _ok(name: str) -> Group:
    def reproduce(out_dir, progress, plant):
        res = forcelab.run("baseline/parallel-force-wall", {"sim.duration": 0.05}, plant=plant)
        m = summary(res)
        write_table(Path(out_dir) / "metrics", list(m), [list(m.values())])
        return f"{name}: {len(res)} ticks\n"
    return Group(name, f"group {name}", reproduce)


def _failing(name: str, kind: str) -> Group:
    """A group that raises in the process that runs it (its pid in the message), after
    writing a table: a ``ValueError`` with a two-line message, or a divergence carrying a
    partial result (an exception that cannot cross a process boundary by pickle)."""
    def reproduce(out_dir, progress, plant):
        write_table(Path(out_dir) / "before", ["x"], [[1.0]])
        if kind == "diverged":
            res = forcelab.run("baseline/impedance-wall", {"sim.duration": 0.02})
            raise SimulationDiverged(f"joint speed too high in pid {os.getpid()}", res, 0.02)
        raise ValueError(f"stored design refused in pid {os.getpid()}\nsecond line")
    return Group(name, f"group {name}", reproduce)


def _groups(monkeypatch, kind="value"):
    groups = {"a": _ok("a"), "b": _failing("b", kind), "c": _ok("c")}
    monkeypatch.setattr(catalog, "groups", lambda: groups)
    return groups


@pytest.mark.parametrize("workers,kind", [(1, "value"), (2, "value"), (2, "diverged")])
def test_a_failed_group_does_not_stop_the_others(tmp_path, monkeypatch, workers, kind):
    _groups(monkeypatch, kind)
    with pytest.raises(ReproduceFailed) as info:
        catalog.reproduce(None, tmp_path, workers=workers)
    exc = info.value
    assert exc.out == tmp_path and list(exc.failures) == ["b"]
    why = exc.failures["b"]
    expected = "SimulationDiverged: joint speed" if kind == "diverged" else "ValueError: stored"
    assert why.startswith(expected) and "second line" not in why and "\n" not in why
    pid = int(why.split("pid ")[1].split()[0])
    assert (pid == os.getpid()) == (workers == 1)          # it failed where it ran
    for g in "ac":
        assert (tmp_path / g / "metrics.csv").is_file() and (tmp_path / g / "metrics.md").is_file()
    assert (tmp_path / "b" / "before.csv").is_file()       # what it wrote before it failed
    if kind == "diverged":
        assert "partial result saved in" in why
        assert forcelab.SimResult.load(tmp_path / "b" / "partial").meta["scenario"]
    text = (tmp_path / "summary.md").read_text()
    assert text.index("## a:") < text.index("## b:") < text.index("## c:")
    assert "a: " in text and "c: " in text and f"**Failed**: {why}" in text
    assert "1 of 3 groups failed" in text
    record = json.loads((tmp_path / "failures.json").read_text())
    assert record == {"failed": [{"group": "b", "reason": why, "not_measured": []}]}
    assert not list(tmp_path.rglob("*.tmp"))
    page = write_index(tmp_path).read_text()
    assert page.count(why.replace("'", "&#x27;")) >= 2    # listed at the top and in b's section
    assert "b (failed)" in page and 'id="b"' in page and 'id="a"' in page


def test_a_rerun_that_succeeds_removes_the_old_failures(tmp_path, monkeypatch):
    groups = _groups(monkeypatch)
    with pytest.raises(ReproduceFailed):
        catalog.reproduce(None, tmp_path, workers=1)
    groups["b"] = _ok("b")
    assert catalog.reproduce(None, tmp_path, workers=1) == tmp_path
    assert not (tmp_path / "failures.json").exists()
    page = write_index(tmp_path).read_text()
    assert "(failed)" not in page and '<div class="failed">' not in page


def test_a_damaged_failures_file_is_refused_by_name(tmp_path):
    (tmp_path / "failures.json").write_text('{"failed": [{"group": "b"}]}')
    with pytest.raises(ValueError, match=r"failures\.json: not a failures file"):
        write_index(tmp_path)


def test_the_cli_writes_the_page_prints_each_failure_and_exits_5(tmp_path, monkeypatch):
    _groups(monkeypatch)
    res = CliRunner().invoke(app, ["reproduce", "--out", str(tmp_path), "--workers", "2"])
    assert res.exit_code == 5, res.output
    lines = [ln for ln in res.output.splitlines() if ln.startswith("forcelab: error:")]
    assert len(lines) == 2 and lines[0].startswith("forcelab: error: group b failed: "
                                                   "ValueError: stored design refused")
    assert "1 reproduce group(s) failed (b)" in lines[1]
    assert (tmp_path / "index.html").is_file() and (tmp_path / "c" / "metrics.csv").is_file()
    assert "b (failed)" in (tmp_path / "index.html").read_text()


@pytest.mark.skipif(threading.current_thread() is not threading.main_thread(),
                    reason="SIGINT interrupts the main thread only")
def test_ctrl_c_stops_the_parallel_groups_at_once(tmp_path, monkeypatch):
    """The first group sends the parent SIGINT once it runs, then every group would sleep a
    minute: the parent stops its workers instead of waiting for them (and for the group
    queued behind them)."""
    parent = os.getpid()

    def slow(name, interrupt):
        def reproduce(out_dir, progress, plant):
            if interrupt:
                os.kill(parent, signal.SIGINT)
            time.sleep(60)
            return name
        return Group(name, name, reproduce)

    groups = {"a": slow("a", True), "b": slow("b", False), "c": slow("c", False)}
    monkeypatch.setattr(catalog, "groups", lambda: groups)
    # Python's own Ctrl-C handler: an earlier test in this worker process may have left
    # another (a dask cluster's, say); with SIGINT ignored the groups would run their minute.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    start = time.monotonic()
    try:
        with pytest.raises(KeyboardInterrupt):
            catalog.reproduce(None, tmp_path, workers=2)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert time.monotonic() - start < 30
    assert not (tmp_path / "summary.md").exists()


@pytest.mark.skipif(threading.current_thread() is not threading.main_thread(),
                    reason="SIGINT interrupts the main thread only")
def test_ctrl_c_delivered_to_another_thread_still_stops_the_parallel_groups(tmp_path,
                                                                           monkeypatch):
    """A Ctrl-C is the process's: the kernel may hand it to any thread that does not block it
    (a BLAS or a library thread), whose C handler only sets Python's flag. The parent's wait
    for its groups must return to the interpreter for the main thread to act on it (CI once
    waited out a group's whole minute): here a helper thread takes the SIGINT itself
    (``pthread_kill``) once the groups sleep."""
    def slow(name):
        def reproduce(out_dir, progress, plant):
            time.sleep(60)
            return name
        return Group(name, name, reproduce)

    groups = {"a": slow("a"), "b": slow("b")}
    monkeypatch.setattr(catalog, "groups", lambda: groups)

    def interrupt_this_thread():
        time.sleep(1.0)
        signal.pthread_kill(threading.get_ident(), signal.SIGINT)

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    helper = threading.Thread(target=interrupt_this_thread, daemon=True)
    start = time.monotonic()
    try:
        helper.start()
        with pytest.raises(KeyboardInterrupt):
            catalog.reproduce(None, tmp_path, workers=2)
    finally:
        signal.signal(signal.SIGINT, previous)
        helper.join(5)
    assert time.monotonic() - start < 30


def _claim(cid: str, run: str = "baseline/parallel-force-wall") -> Claim:
    return Claim(cid, f"claim {cid}", "< 1 N", "N", (run,), lambda rs: 0.5, below(1.0))


def _judged_group(name: str, fail: bool = False) -> Group:
    """A group whose report writes its claims table (one claim, judged ``holds`` under the
    exact model, without running anything), then returns or, with ``fail``, raises."""
    claims = (_claim(f"{name.upper()}-1"),)

    def reproduce(out_dir, progress, plant):
        row = [claims[0].id, claims[0].statement, "< 1 N", "N", "", "0.5", HOLDS,
               *[""] * (len(HEADER) - 7)]
        write_table(Path(out_dir) / "claims", HEADER, [row])
        if fail:
            raise RuntimeError("figure backend missing")
        return f"{name}\n"
    return Group(name, f"group {name}", reproduce, claims)


def _with_claims(group: Group, claims) -> Group:
    return Group(group.name, group.summary, group.reproduce, tuple(claims))


@pytest.mark.parametrize("workers", [1, 2])
def test_a_failed_groups_claims_are_not_measured_and_counted(tmp_path, monkeypatch, workers):
    """b fails before judging its two claims, over a claims.csv an earlier run left in its
    folder (all holding): the earlier verdicts are replaced by "not measured" (under every
    condition the model plant judges), failures.json lists them, and the
    tally counts them in summary.md, on the page, in claims.csv and on the console."""
    b_claims = (_claim("B-1"), _claim("B-2", "baseline/impedance-wall"))
    groups = {"a": _judged_group("a"), "b": _with_claims(_failing("b", "value"), b_claims),
              "c": _ok("c")}
    monkeypatch.setattr(catalog, "groups", lambda: groups)
    stale = [[c.id, c.statement, "", "", "", "0.1", HOLDS, *[""] * (len(HEADER) - 7)]
             for c in b_claims]
    write_table(tmp_path / "b" / "claims", HEADER, stale)
    for f in (tmp_path / "b").iterdir():                   # an hour ago
        os.utime(f, (time.time() - 3600, time.time() - 3600))
    res = CliRunner().invoke(app, ["reproduce", "--out", str(tmp_path), "--workers",
                                   str(workers)])
    assert res.exit_code == 5, res.output
    line = ("3 claims: 1 hold, 0 hold for the improved variant, 0 do not hold, 2 not measured "
            "(exact model)")
    assert line in res.output                              # the console
    with (tmp_path / "b" / "claims.csv").open(newline="") as fh:
        got = list(csv.DictReader(fh))
    assert [r["id"] for r in got] == ["B-1", "B-2"]
    assert [r["exact model: verdict"] for r in got] == [NOT_MEASURED] * 2
    for label, _, _ in CONDITIONS:                         # the model plant judges all four
        assert [r[f"{label}: verdict"] for r in got] == [NOT_MEASURED] * 2
    assert all(r["exact model: measured"] == "" for r in got)
    record = json.loads((tmp_path / "failures.json").read_text())
    assert record["failed"][0]["not_measured"] == ["B-1", "B-2"]
    summary_md = (tmp_path / "summary.md").read_text()
    assert f"Claims: {line}." in summary_md
    assert "Its 2 claims are not measured (B-1, B-2)." in summary_md
    page = (tmp_path / "index.html").read_text()
    cells = 2 * len(CONDITIONS)
    assert f"<b>{line}.</b>" in page and page.count("<b>not measured</b>") == cells
    assert '<h2 id="b">b (did not run)</h2>' in page and "did not run</b>: <code>" in page
    assert page.count('class="unmeasured"') >= cells
    assert "0.1" not in page.split("<h2")[1]               # the earlier verdicts are gone
    with (tmp_path / "claims.csv").open(newline="") as fh:
        every = list(csv.DictReader(fh))
    assert [(r["group"], r["exact model: verdict"]) for r in every] == [
        ("a", HOLDS), ("b", NOT_MEASURED), ("b", NOT_MEASURED)]


def test_claims_judged_before_the_failure_are_kept(tmp_path, monkeypatch):
    """A group that wrote its claims table in this reproduce, then failed (a figure, say),
    keeps its verdicts; the page still says it did not complete."""
    groups = {"a": _judged_group("a", fail=True), "c": _ok("c")}
    monkeypatch.setattr(catalog, "groups", lambda: groups)
    with pytest.raises(ReproduceFailed):
        catalog.reproduce(None, tmp_path, workers=1)
    assert json.loads((tmp_path / "failures.json").read_text())["failed"][0][
        "not_measured"] == []
    page = write_index(tmp_path).read_text()
    assert ("1 claim: 1 hold, 0 hold for the improved variant, 0 do not hold, 0 not measured "
            "(exact model)") in page
    assert "a (did not run)" in page and "RuntimeError: figure backend missing" in page


def test_a_failed_group_without_claims_has_its_row_in_the_tally(tmp_path, monkeypatch):
    groups = {"a": _judged_group("a"), "b": _failing("b", "value")}
    monkeypatch.setattr(catalog, "groups", lambda: groups)
    with pytest.raises(ReproduceFailed):
        catalog.reproduce(None, tmp_path, workers=1)
    page = write_index(tmp_path).read_text()
    tally_table = page.split('<p class="tally">')[1].split("</table>")[0]
    assert 'href="#b">b</a> <b class="failed">did not run</b></td><td>0</td>' in tally_table


def test_a_page_that_cannot_be_written_is_one_line_and_exit_5_not_a_bug(tmp_path, monkeypatch):
    """A group wrote a departures.json the page cannot read: summary.md is written, the page
    is not, and the CLI says so in one line, exit 5 (it was exit 1, "a bug", with no word
    of the summary)."""
    def damaged(out_dir, progress, plant):
        (Path(out_dir) / "departures.json").write_text("{}")
        write_table(Path(out_dir) / "metrics", ["x"], [[1.0]])
        return "a\n"
    monkeypatch.setattr(catalog, "groups", lambda: {"a": Group("a", "group a", damaged)})
    res = CliRunner().invoke(app, ["reproduce", "--out", str(tmp_path), "--workers", "1"])
    assert res.exit_code == 5, res.output
    lines = [ln for ln in res.output.splitlines() if ln.startswith("forcelab: error:")]
    assert len(lines) == 1 and "the page could not be written: " in lines[0]
    assert "departures.json: not a departures file" in lines[0]
    assert (tmp_path / "summary.md").is_file() and not (tmp_path / "index.html").exists()
