"""Every file in ``examples/`` loads, and ``analyze`` gives the class and the number
of self-stresses that ``examples/README.md`` states for it.

The expectations are read from the README's table, so the documentation and the
files cannot drift apart: a file without a row, or a row without a file, fails.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest

from granstress.cli import main
from granstress.model.io import load_array
from granstress.periodic.analysis import analyze

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
_ROW = re.compile(r"^\|\s*`(?P<file>[^`]+)`\s*\|\s*(?P<cls>[\w-]+)\s*\|\s*(?P<s>\d+)\s*\|")


def readme_table() -> dict[str, tuple[str, int]]:
    """file name -> (class, self-stresses), from the table of ``examples/README.md``."""
    rows = {}
    for line in (EXAMPLES / "README.md").read_text().splitlines():
        m = _ROW.match(line)
        if m:
            rows[m["file"]] = (m["cls"], int(m["s"]))
    return rows


TABLE = readme_table()


def test_every_file_has_a_row_and_every_row_a_file() -> None:
    files = {p.name for p in EXAMPLES.iterdir() if p.suffix in (".json", ".toml")}
    assert len(TABLE) >= 9
    assert files == set(TABLE)


def test_one_example_per_class() -> None:
    classes = {cls for cls, _ in TABLE.values()}
    assert {"GL", "FPA", "DL", "mixed", "hyperstatic", "hypostatic"} <= classes


@pytest.mark.parametrize("name", sorted(TABLE))
def test_example_has_the_stated_class(name: str) -> None:
    cls, self_stresses = TABLE[name]
    an = analyze(load_array(EXAMPLES / name))
    assert an.class_ == cls
    assert an.self_stresses == self_stresses


@pytest.mark.parametrize("name", sorted(TABLE))
def test_analyze_json_states_it(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["analyze", str(EXAMPLES / name), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert (report["class"], report["self_stresses"]) == TABLE[name]


_MADE = re.compile(r"`granstress (lattice [^`]+)`")


@pytest.mark.parametrize("name", sorted(TABLE))
def test_generated_examples_are_rebuilt_by_their_command(
    name: str, capsys: pytest.CaptureFixture[str]
) -> None:
    line = next(li for li in (EXAMPLES / "README.md").read_text().splitlines() if f"`{name}`" in li)
    made = _MADE.search(line)
    if made is None:  # a contract example, not generated
        assert "contract example" in line
        return
    assert main(made[1].split()) == 0
    _assert_same_json(
        json.loads(capsys.readouterr().out), json.loads((EXAMPLES / name).read_text())
    )


def _assert_same_json(a: object, b: object, path: str = "") -> None:
    """Equal documents, numbers to 1e-12 relative (the last bit of a normal may differ
    between BLAS builds)."""
    if isinstance(a, dict) and isinstance(b, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            _assert_same_json(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list) and isinstance(b, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _assert_same_json(x, y, f"{path}[{i}]")
    elif isinstance(a, float | int) and isinstance(b, float | int) and not isinstance(a, bool):
        assert math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-14), (path, a, b)
    else:
        assert a == b, path
