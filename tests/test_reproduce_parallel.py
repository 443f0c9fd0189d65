"""``reproduce`` in parallel processes writes exactly what the serial run writes, in the
groups' order (the wall-clock times a run records are the only thing two runs never share)."""

import os
from pathlib import Path

import pytest

import forcelab
from forcelab.metrics import summary
from forcelab.report.tables import write_table
from forcelab.scenario import Group
from forcelab.scenarios import catalog


def _group(name: str, duration: float) -> Group:
    def reproduce(out_dir, progress, plant):
        res = forcelab.run("baseline/parallel-force-wall", {"sim.duration": duration},
                           plant=plant)
        m = {k: v for k, v in summary(res).items()}
        write_table(Path(out_dir) / "metrics", list(m), [list(m.values())])
        return f"{name}: {len(res)} ticks, RMS force {m['rms_force']!r}\n"
    return Group(name, f"a short run of {duration} s", reproduce)


@pytest.mark.skipif(not hasattr(os, "fork"), reason="the pool's workers inherit the groups")
def test_parallel_groups_write_what_the_serial_run_writes(tmp_path, monkeypatch):
    groups = {"a": _group("a", 0.3), "b": _group("b", 0.1), "c": _group("c", 0.2)}
    monkeypatch.setattr(catalog, "groups", lambda: groups)
    serial = catalog.reproduce(None, tmp_path / "serial", workers=1)
    parallel = catalog.reproduce(None, tmp_path / "parallel", workers=2)
    files = sorted(p.relative_to(serial) for p in serial.rglob("*") if p.is_file())
    assert len(files) == 8       # summary.md, provenance.json and each group's CSV + Markdown
    assert files == sorted(p.relative_to(parallel) for p in parallel.rglob("*") if p.is_file())
    for f in files:
        assert (serial / f).read_bytes() == (parallel / f).read_bytes(), f
    text = (parallel / "summary.md").read_text()
    assert text.index("## a:") < text.index("## b:") < text.index("## c:")


@pytest.mark.skipif(not hasattr(os, "fork"), reason="the pool's workers inherit the groups")
def test_a_parallel_reproduce_starts_the_costliest_groups_first(tmp_path, monkeypatch):
    """The pool starts the groups by ``Group.cost``, highest first (so that the longest does
    not start last), and the summary keeps the catalog's order."""
    import dataclasses

    groups = {n: dataclasses.replace(_group(n, 0.05), cost=c)
              for n, c in (("a", 0.5), ("b", 3.0), ("c", 1.0))}
    monkeypatch.setattr(catalog, "groups", lambda: groups)
    started = []
    out = catalog.reproduce(None, tmp_path, workers=2, announce=lambda g: started.append(g.name))
    assert started == ["b", "c", "a"]
    text = (out / "summary.md").read_text()
    assert text.index("## a:") < text.index("## b:") < text.index("## c:")
