"""Start-up: ``granstress --help`` imports no command module and no numerics; the command
list is the modules' own; help text fails like any output (no timing here: bench/startup.py)."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

import pytest
from clitools import ENV, granstress_command

from granstress.cli import COMMANDS, HELP, build_parser, command_of

HEAVY = ("numpy", "scipy", "pydantic", "rich", "pyarrow", "matplotlib", "dask")


def _modules_after(argv: list[str]) -> set[str]:
    """The top-level modules loaded by ``main(argv)`` in a fresh interpreter."""
    code = (
        "import sys, json\n"
        "from granstress.cli import main\n"
        "try:\n"
        f"    main({argv!r})\n"
        "except SystemExit:\n"
        "    pass\n"
        "sys.__stderr__.write(json.dumps(sorted(sys.modules)))\n"
    )
    r = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=ENV, timeout=120
    )
    return set(json.loads(r.stderr.strip().splitlines()[-1]))


@pytest.mark.parametrize("argv", [["--help"], ["--version"], []])
def test_the_command_list_loads_no_numerics_and_no_command_module(argv):
    loaded = _modules_after(argv)
    assert not [m for m in HEAVY if m in loaded], sorted(m for m in HEAVY if m in loaded)
    commands = {f"granstress.cli.{module}" for _name, module in COMMANDS}
    assert not commands & loaded, sorted(commands & loaded)
    assert not {m for m in loaded if m.startswith("granstress.transmission")}


def test_a_command_loads_only_its_own_module():
    loaded = _modules_after(["lattice", "--help"])
    assert "granstress.cli.lattice" in loaded
    others = {f"granstress.cli.{m}" for n, m in COMMANDS if n != "lattice"}
    assert not others & loaded, sorted(others & loaded)
    assert "scipy" not in loaded and "granstress.transmission" not in loaded


def test_the_listed_help_is_each_module_s_own():
    full = build_parser()
    action = next(a for a in full._actions if isinstance(a, argparse._SubParsersAction))
    own = {a.dest: a.help for a in action._choices_actions}
    assert set(HELP) == {name for name, _ in COMMANDS}
    assert {name: HELP[name] for name in own} == own
    light = build_parser(None)
    light_action = next(a for a in light._actions if isinstance(a, argparse._SubParsersAction))
    assert list(light_action.choices) == [name for name, _ in COMMANDS]
    assert light.format_help() == full.format_help()


@pytest.mark.parametrize(
    ("argv", "command"),
    [
        (["lattice", "triangular"], "lattice"),
        (["--version"], None),
        (["-h", "respond", "--width", "3"], "respond"),
        (["nonsense", "lattice"], None),
        (["--", "lattice"], None),
        ([], None),
    ],
)
def test_the_command_is_found_before_parsing(argv, command):
    assert command_of(argv) == command


def _one_line(err: bytes, text: str) -> None:
    lines = err.decode().strip().splitlines()
    assert lines == [f"granstress: error: cannot write to standard output: {text}"], err


@pytest.mark.parametrize("argv", [["--help"], ["lattice", "--help"], ["--version"]])
def test_help_into_a_full_device_is_one_line_and_fails(tmp_path, argv):
    with open("/dev/full", "w") as full:
        r = subprocess.run(
            [*granstress_command(), *argv], stdout=full, stderr=subprocess.PIPE, env=ENV,
            cwd=tmp_path, timeout=120,
        )  # fmt: skip
    assert r.returncode == 1
    _one_line(r.stderr, "No space left on device")


def test_help_with_standard_output_closed_is_one_line_and_fails(tmp_path):
    cmd = " ".join([*granstress_command(), "--help"]) + " >&-"
    r = subprocess.run(cmd, shell=True, stderr=subprocess.PIPE, env=ENV, cwd=tmp_path, timeout=120)
    assert r.returncode == 1
    _one_line(r.stderr, "it is closed")
