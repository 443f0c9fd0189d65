"""The README's examples run as written: every Python block, and every ``forcelab`` command of
the bash blocks (the quick start's ``pip install`` lines are what CI itself runs)."""

import re
import shlex
from pathlib import Path

import pytest
from typer.testing import CliRunner

from forcelab.cli import app

README = (Path(__file__).parents[1] / "README.md").read_text()
BLOCKS = re.findall(r"```(\w+)\n(.*?)```", README, flags=re.S)
PYTHON = [code for lang, code in BLOCKS if lang == "python"]
ALL_COMMANDS = [line.split("#")[0].strip() for lang, code in BLOCKS if lang == "bash"
                for line in code.splitlines() if line.startswith("forcelab ")]
#: A command that drives a real robot (``--robot IP``) needs one: its options are parsed
#: here, and the same commands run against franky-sim in tests/test_hardware_sim.py
#: (``test_cli_runs_a_scenario_on_the_robot``, with the simulator's address and options).
ROBOT = [c for c in ALL_COMMANDS if "--robot" in shlex.split(c)]
COMMANDS = [c for c in ALL_COMMANDS if c not in ROBOT]


def test_the_readme_has_examples():
    assert len(PYTHON) >= 2 and len(COMMANDS) >= 5


@pytest.mark.parametrize("code", PYTHON, ids=[f"python-{i}" for i in range(len(PYTHON))])
def test_python_example_runs(code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})


@pytest.mark.parametrize("command", COMMANDS)
def test_cli_example_runs(command, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = CliRunner().invoke(app, shlex.split(command)[1:])
    assert res.exit_code == 0, res.output


def test_the_readme_has_robot_commands_and_they_parse():
    """Each ``--robot`` command's arguments parse as ``forcelab run``'s (a misspelt option or
    a missing value fails here), without connecting to anything."""
    from typer.main import get_command

    assert len(ROBOT) >= 2
    run = get_command(app).commands["run"]
    for command in ROBOT:
        args = shlex.split(command)[2:]
        ctx = run.make_context("run", list(args))
        assert ctx.params["robot"] == args[args.index("--robot") + 1], command


def test_the_readme_and_the_help_list_every_exit_status():
    """The README's exit-status table and ``forcelab --help`` name exactly the statuses the
    CLI uses (:data:`forcelab.cli.EXIT_CODES`)."""
    from forcelab.cli import EXIT_CODES

    table = re.search(r"\*\*Exit status\.\*\*.*?\n\n(\|.*?)\n\n", README, flags=re.S)
    assert table, "no exit-status table in the README"
    codes = [int(m) for m in re.findall(r"^\| (\d+) \|", table.group(1), flags=re.M)]
    assert codes == list(EXIT_CODES)
    res = CliRunner().invoke(app, ["--help"])
    assert res.exit_code == 0
    text = " ".join(res.output.replace("│", " ").split())
    assert all(f"{k} {v.split()[0]}" in text for k, v in EXIT_CODES.items()), text
