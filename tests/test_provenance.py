"""Provenance in every output: a run's ``meta.json``, reproduce's ``summary.md`` and
``provenance.json``, and the page's footer; each field checked against the running process."""

import html
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import cvxpy
import mujoco
import numpy as np
import pinocchio
import pytest
import scipy
from threadpoolctl import threadpool_info

import forcelab
from forcelab.provenance import one_line, provenance
from forcelab.report.html import write_index
from forcelab.report.tables import write_table
from forcelab.scenario import Group
from forcelab.scenarios import catalog
from forcelab.sim.result import SimResult


def _blas_kernels():
    return sorted(i["architecture"] for i in threadpool_info() if i["user_api"] == "blas")


def _assert_truthful(prov: dict) -> None:
    assert prov["forcelab"] == forcelab.__version__
    assert prov["python"] == platform.python_version()
    want = {"numpy": np.__version__, "scipy": scipy.__version__, "pin": pinocchio.__version__,
            "mujoco": mujoco.__version__, "cvxpy": cvxpy.__version__}
    assert {k: prov["packages"][k] for k in want} == want
    assert {"clarabel", "scs"} <= set(prov["packages"])
    assert prov["cpu"] and prov["blas"]
    assert sorted(b["kernel"] for b in prov["blas"]) == _blas_kernels()
    assert prov["openblas_coretype"] == (os.environ.get("OPENBLAS_CORETYPE") or None)


@pytest.fixture(scope="module")
def result():
    return forcelab.run("baseline/impedance-wall", {"sim.duration": 0.05})


def test_a_saved_run_records_its_provenance_and_loads_back(result, tmp_path):
    d = result.save(tmp_path / "run")
    meta = json.loads((d / "meta.json").read_text())
    _assert_truthful(meta["provenance"])
    back = SimResult.load(d)
    assert back.meta["provenance"] == meta["provenance"]
    assert back.meta["scenario"] == "baseline/impedance-wall"


def test_a_loaded_result_saved_again_keeps_the_provenance_it_was_made_with(result, tmp_path):
    d = result.save(tmp_path / "run")
    meta = json.loads((d / "meta.json").read_text())
    meta["provenance"]["cpu"] = "the machine it was made on"
    (d / "meta.json").write_text(json.dumps(meta))
    again = SimResult.load(d).save(tmp_path / "copy")
    assert json.loads((again / "meta.json").read_text())["provenance"]["cpu"] == \
        "the machine it was made on"


def test_openblas_coretype_is_recorded_when_set(monkeypatch):
    monkeypatch.setenv("OPENBLAS_CORETYPE", "Haswell")
    assert provenance()["openblas_coretype"] == "Haswell"
    assert one_line().endswith("; OPENBLAS_CORETYPE=Haswell")
    monkeypatch.delenv("OPENBLAS_CORETYPE")
    assert provenance()["openblas_coretype"] is None and "CORETYPE" not in one_line()


def test_a_forced_kernel_is_the_kernel_recorded():
    """OpenBLAS reads OPENBLAS_CORETYPE at load: a process started with it runs, and records,
    that kernel (Sandybridge runs on any x86-64 CPU)."""
    if platform.machine() not in ("x86_64", "AMD64"):
        pytest.skip("OpenBLAS's Sandybridge kernel is an x86-64 kernel")
    code = ("import json; from forcelab.provenance import provenance; "
            "from threadpoolctl import threadpool_info; p = provenance(); "
            "print(json.dumps([p, [i['architecture'] for i in threadpool_info() "
            "if i['user_api'] == 'blas']]))")
    env = dict(os.environ, OPENBLAS_CORETYPE="Sandybridge")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, timeout=120, check=True)
    prov, kernels = json.loads(out.stdout)
    assert prov["openblas_coretype"] == "Sandybridge"
    assert sorted(b["kernel"] for b in prov["blas"]) == sorted(kernels)
    assert {k.lower() for k in kernels} == {"sandybridge"}


def _cheap_group(out_dir, progress, plant):
    write_table(Path(out_dir) / "t", ["x"], [[1.0]])
    return "one table\n"


@pytest.fixture
def reproduced(tmp_path, monkeypatch):
    groups = {"g": Group("g", "a cheap group", _cheap_group)}
    monkeypatch.setattr(catalog, "groups", lambda: groups)
    return catalog.reproduce(None, tmp_path / "out", workers=1)


def test_reproduce_records_its_provenance_in_summary_and_provenance_json(reproduced):
    prov = json.loads((reproduced / "provenance.json").read_text())
    _assert_truthful(prov)
    text = (reproduced / "summary.md").read_text()
    tail = text[text.index("## Provenance"):]
    assert one_line(prov) in tail and np.__version__ in tail
    assert all(b["kernel"] in tail for b in prov["blas"])


def test_the_page_footer_shows_the_provenance_of_the_files(reproduced):
    prov = json.loads((reproduced / "provenance.json").read_text())
    page = write_index(reproduced).read_text()
    footer = page[page.index("<footer>"):]
    assert html.escape(one_line(prov)) in footer and np.__version__ in footer
    # rebuilt from the files, the page describes them, not the process that rebuilds it
    prov["packages"]["numpy"] = "9.9.9"
    (reproduced / "provenance.json").write_text(json.dumps(prov))
    footer = write_index(reproduced).read_text().split("<footer>")[1]
    assert "numpy 9.9.9" in footer and np.__version__ not in footer


@pytest.mark.parametrize("text,says", [(None, "unknown (no provenance.json"),
                                       ("{not json", "unknown (provenance.json unreadable"),
                                       ("[1, 2]", "unknown (provenance.json unreadable"),
                                       ('{"python": "3.11.7"}', "forcelab unknown; Python 3.11.7")])
def test_the_footer_falls_back_to_unknown(reproduced, text, says):
    path = reproduced / "provenance.json"
    if text is None:
        path.unlink()
    else:
        path.write_text(text)
    footer = write_index(reproduced).read_text().split("<footer>")[1]
    assert f"Provenance: {says}" in footer
