"""Issue 25, a CLI that starts fast: the light name index (``forcelab.scenarios.index``) is
the built catalog's names and summaries, and ``forcelab --help``, ``list``, ``<cmd> --help``
and ``describe``'s refusal of an unknown name import none of the heavy packages (asserted on
``sys.modules`` in a fresh interpreter; the wall time is in docs/performance.md, not here)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import forcelab
from forcelab import comparison
from forcelab.scenarios import catalog, index, make_index

SRC = Path(forcelab.__file__).parents[1]
#: What starting the CLI must not import: the heavy third-party packages, and the parts of
#: forcelab that pull them in (the controllers, the plants, the studies, the built catalog).
HEAVY = ("pinocchio", "scipy", "mujoco", "matplotlib", "cvxpy", "dask", "forcelab.controllers",
         "forcelab.plants", "forcelab.studies", "forcelab.scenario", "forcelab.scenarios.catalog",
         "forcelab.comparison")


def _imported_by(code: str) -> dict:
    """Run ``code`` in a fresh interpreter on this checkout; what it left in ``sys.modules``
    of :data:`HEAVY`, what it printed and its exit status (``SystemExit`` caught)."""
    probe = (
        "import contextlib, io, json, sys\n"
        "out, code = io.StringIO(), 0\n"
        "with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):\n"
        "    try:\n"
        + "".join(f"        {line}\n" for line in code.splitlines()) +
        "    except SystemExit as exc:\n"
        "        code = exc.code\n"
        f"heavy = [m for m in {HEAVY!r} if m in sys.modules]\n"
        "print(json.dumps({'heavy': heavy, 'out': out.getvalue(), 'code': code}))\n")
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          env=env, check=True, timeout=120)
    return json.loads(done.stdout.strip().splitlines()[-1])


# ------------------------------------------------------------------ the index is the catalog
def test_the_index_holds_the_built_catalogs_names_and_summaries():
    table = index._table()
    built = make_index.built()
    # compared part by part, so that a failure names which part drifted
    assert list(table["scenarios"]) == list(built["scenarios"]) == catalog.names()
    assert table["scenarios"] == built["scenarios"]
    assert table["pairs"] == built["pairs"] == catalog.pair_names()
    assert table["task_controllers"] == built["task_controllers"]
    assert list(table["task_controllers"]) == comparison.task_names()
    assert table["groups"] == built["groups"] == list(catalog.groups())
    assert index.all_names() == catalog.all_names()
    assert index.twin_names() == catalog.twin_names()
    assert catalog.ALIASES is index.ALIASES and catalog.TWIN == index.TWIN
    # and the file is what --write would write now (python -m forcelab.scenarios.make_index --write)
    assert index.TABLE.read_text() == make_index.render(built), (
        "stale: python -m forcelab.scenarios.make_index --write")


def test_the_check_fails_on_a_stale_table_and_write_makes_it_current(tmp_path, monkeypatch,
                                                                     capsys):
    stale = tmp_path / "index_table.py"
    stale.write_text(index.TABLE.read_text().replace("'zhou/config-a':", "'zhou/config-z':"))
    monkeypatch.setattr(index, "TABLE", stale)
    assert make_index.main(["--check"]) == 1
    assert "stale" in capsys.readouterr().err
    assert make_index.main(["--write"]) == 0 and make_index.main(["--check"]) == 0
    assert "'zhou/config-a':" in stale.read_text()
    assert make_index.main([]) == 2


@pytest.mark.parametrize("name", ["zhou/config-z", "wall-slide-2dof/impedence",
                                  "wall-slide-2dof/impedance-realistik", "nope", ""])
def test_check_refuses_an_unknown_name_as_the_catalog_does(name):
    with pytest.raises(ValueError) as theirs:
        catalog.get(name)
    with pytest.raises(ValueError) as mine:
        index.check(name)
    assert str(mine.value) == str(theirs.value)


def test_check_accepts_every_name_the_catalog_accepts():
    for name in [*catalog.all_names(), *catalog.twin_names()]:
        assert index.check(name) == name


# ------------------------------------------------------------------ what starting imports
def test_importing_the_cli_and_the_scenarios_package_imports_nothing_heavy():
    got = _imported_by("import forcelab.cli, forcelab.scenarios, forcelab.scenarios.index")
    assert got["heavy"] == []
    # the catalog itself loads what a scenario is, and the studies, on its first lookup
    got = _imported_by("import forcelab.scenarios.catalog\nimport forcelab\nforcelab.run")
    assert got["heavy"] == ["forcelab.scenarios.catalog"]


@pytest.mark.parametrize("argv", [["--help"], ["list"], ["run", "--help"], ["list", "--help"],
                                  ["describe", "--help"], ["reproduce", "--help"],
                                  ["sweep", "--help"], ["compare", "--help"]])
def test_help_and_list_import_nothing_heavy(argv):
    got = _imported_by(f"from forcelab.cli import main\nmain({argv!r})")
    assert got["code"] == 0, got["out"]
    assert got["heavy"] == []
    assert "Usage" in got["out"] if "--help" in argv else "reproduce groups: " in got["out"]


def test_describe_refuses_an_unknown_name_without_building_the_catalog():
    got = _imported_by("from forcelab.cli import main\nmain(['describe', 'zhou/config-z'])")
    assert got["code"] == 2
    assert got["out"].startswith("forcelab: error: unknown scenario 'zhou/config-z'; did you "
                                 "mean zhou/config-b, zhou/config-a,")
    assert got["heavy"] == []


def test_the_lazy_scenarios_package_gives_the_catalogs_objects():
    """``forcelab.scenarios`` is lazy (PEP 562) but every public name is the catalog's."""
    from forcelab import scenarios
    from forcelab.scenarios import sweeps

    for name in scenarios.__all__:
        assert name in dir(scenarios)
        value = getattr(scenarios, name)
        assert value is getattr(sweeps if name in ("sweep", "SweepPoint") else
                                catalog if name not in ("Scenario", "Setup", "Group") else
                                forcelab.scenario, name)
    assert scenarios.catalog is catalog and scenarios.index is index
    with pytest.raises(AttributeError, match="has no attribute 'nope'"):
        scenarios.nope  # noqa: B018 (the lookup is what raises)
