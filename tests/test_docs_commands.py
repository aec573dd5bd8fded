"""The documentation matches the program.

* Every option of every command (the argparse parsers that ``granstress.cli``
  builds) has a row in the command's section of ``docs/cli.md``.
* Every key that ``analyze --json``, ``lattice``, ``respond --json``,
  ``modes --json`` and ``reproduce`` (its ``results.json``) write is named in
  ``docs/format.md``.
* The Python code blocks of ``README.md`` and ``docs/*.md`` run, in a temporary
  folder holding a copy of ``examples/`` and the files that the documents' own
  ``granstress lattice ... > FILE`` commands write. A block preceded by a line
  ``<!-- not run: reason -->`` is skipped by design (never because a file is missing).
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from granstress.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
EXAMPLES = ROOT / "examples"
FORMAT = (DOCS / "format.md").read_text()


# ---------------------------------------------------------------------- options
def subparsers() -> dict[str, argparse.ArgumentParser]:
    """Sub-command name -> its parser."""
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def cli_sections() -> dict[str, str]:
    """Command name -> the text of its section of ``docs/cli.md``."""
    text = (DOCS / "cli.md").read_text()
    parts = re.split(r"^## `granstress (\w+)[^`]*`\s*$", text, flags=re.M)
    return {parts[i]: parts[i + 1] for i in range(1, len(parts), 2)}


COMMANDS = sorted(subparsers())


def test_every_command_has_a_section() -> None:
    assert set(cli_sections()) == set(COMMANDS)


def actions(parser: argparse.ArgumentParser) -> list[argparse.Action]:
    """The parser's actions and, for a command with its own sub-commands
    (``ensemble run``), theirs: all documented in the command's one section."""
    out = []
    for action in parser._actions:
        out.append(action)
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                out += actions(sub)
    return out


@pytest.mark.parametrize("command", COMMANDS)
def test_every_option_is_documented(command: str) -> None:
    section = cli_sections()[command]
    rows = [line for line in section.splitlines() if line.startswith("| `")]
    missing = []
    for action in actions(subparsers()[command]):
        if isinstance(action, argparse._HelpAction):
            continue
        names = action.option_strings or [action.metavar or action.dest.upper()]
        for name in names:
            if not any(re.match(rf"\| `{re.escape(name)}[` ]", row) for row in rows):
                missing.append(name)
    assert not missing, f"options of {command} missing from docs/cli.md: {missing}"


# ---------------------------------------------------------------------- JSON keys
def keys(obj: object, skip: frozenset[str] = frozenset()) -> set[str]:
    """Every dict key in a JSON value, recursively, not entering the keys in skip."""
    out: set[str] = set()
    if isinstance(obj, dict):
        for k, v in obj.items():
            out.add(k)
            if k not in skip:
                out |= keys(v, skip)
    elif isinstance(obj, list):
        for v in obj:
            out |= keys(v, skip)
    return out


def undocumented(found: set[str]) -> list[str]:
    return sorted(k for k in found if f"`{k}`" not in FORMAT)


def run_json(argv: list[str], capsys: pytest.CaptureFixture[str]) -> dict:
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_analyze_and_lattice_keys_are_documented(capsys: pytest.CaptureFixture[str]) -> None:
    found: set[str] = set()
    for path in sorted(EXAMPLES.glob("*.json")):
        report = run_json(["analyze", str(path), "--json"], capsys)
        found |= keys(report, skip=frozenset({"terms"}))  # monomials of det Q(k)
    for name in ("fcc", "triangular"):
        array = run_json(["lattice", name, "--seed", "1"], capsys)
        found |= keys(array)
    assert not undocumented(found)


@pytest.mark.slow
def test_respond_and_modes_keys_are_documented(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    honeycomb = str(EXAMPLES / "honeycomb-frictional.json")
    tri = tmp_path / "tri.json"
    tri.write_text(json.dumps(run_json(["lattice", "triangular"], capsys)))
    fcc = tmp_path / "fcc.json"
    fcc.write_text(json.dumps(run_json(["lattice", "fcc", "--seed", "1"], capsys)))
    runs = [
        ["respond", honeycomb, "--width", "40", "--depth", "12", "--layer", "auto"],
        ["respond", str(tri), "--width", "40", "--depth", "20", "--stream"],
        ["respond", str(tri), "--width", "20", "--depth", "10", "--load", "distributed"],
        ["respond", str(tri), "--width", "20", "--depth", "10", "--load", "gravity"]
        + ["--sides", "walls"],
        ["respond", str(tri), "--width", "20", "--depth", "10", "--method", "spsolve"],
        ["respond", str(fcc), "--width", "6", "--depth", "4"],
        ["modes", honeycomb, "--layer", "1", "1"],
        ["modes", str(EXAMPLES / "triangular-frictionless.json")],
    ]
    found: set[str] = set()
    for argv in runs:
        found |= keys(run_json([*argv, "--json"], capsys))
    assert not undocumented(found)


def test_reproduce_results_keys_are_documented(quick_report: tuple[Path, int]) -> None:
    # the session's ``reproduce --quick`` report (tests/conftest.py)
    out, rc = quick_report
    assert rc in (0, 1)
    results = json.loads((out / "results.json").read_text())
    # each section's "results" holds its own measured numbers, by name
    assert not undocumented(keys(results, skip=frozenset({"results"})))


# ---------------------------------------------------------------------- code blocks
_BLOCK = re.compile(r"(?P<before>[^\n]*)\n```python\n(?P<code>.*?)\n```", re.S)
_MAKES = re.compile(r"granstress (lattice [^`>\n]+?)\s*>\s*([\w.-]+\.json)")


def documents() -> list[Path]:
    return [ROOT / "README.md", *sorted(DOCS.glob("*.md"))]


def python_blocks() -> list[tuple[str, str]]:
    """(id, code) of every Python block meant to run."""
    out = []
    for doc in documents():
        text = doc.read_text()
        for i, m in enumerate(_BLOCK.finditer("\n" + text)):
            if m["before"].strip().startswith("<!-- not run"):
                continue
            out.append((f"{doc.relative_to(ROOT)}#{i + 1}", m["code"]))
    return out


@pytest.fixture(scope="module")
def workdir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with ``examples/`` and every file the documents' lattice commands write."""
    work = tmp_path_factory.mktemp("docs")
    shutil.copytree(EXAMPLES, work / "examples")
    for doc in documents():
        for command, name in _MAKES.findall(doc.read_text()):
            if not (work / name).exists():
                argv = command.replace("\\", " ").split()
                done = subprocess.run(
                    [sys.executable, "-m", "granstress", *argv],
                    capture_output=True,
                    text=True,
                    check=True,
                )
                (work / name).write_text(done.stdout)
    return work


BLOCKS = python_blocks()


def test_readme_block_is_run() -> None:
    assert any(name.startswith("README.md#") for name, _ in BLOCKS)


@pytest.mark.slow
@pytest.mark.parametrize(("name", "code"), BLOCKS, ids=[name for name, _ in BLOCKS])
def test_python_block_runs(name: str, code: str, workdir: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-c", code],
        cwd=workdir,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, f"{name} failed:\n{done.stderr[-2000:]}"
