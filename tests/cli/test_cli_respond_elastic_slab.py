"""``granstress respond FILE --closure elastic --width W --depth H``: slabs of compliant
grains: run as a user runs them (a subprocess), the errors in process."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from granstress.cli import main
from granstress.model.generators import generate
from granstress.model.io import dumps_array
from granstress.transmission.pointload import respond


def granstress(*argv: str) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).parent / "granstress"
    cmd = [str(exe)] if exe.is_file() else [sys.executable, "-m", "granstress"]
    env = {k: v for k, v in os.environ.items() if k not in ("FORCE_COLOR", "TTY_COMPATIBLE")}
    env["COLUMNS"] = "100"
    return subprocess.run(
        [*cmd, *argv], capture_output=True, text=True, env=env, timeout=120, check=False
    )


@pytest.fixture
def disks(tmp_path: Path) -> Path:
    path = tmp_path / "disks.json"
    path.write_text(dumps_array(generate("disks_triangular")))
    return path


def test_elastic_slab_json(disks: Path) -> None:
    proc = granstress(
        "respond", str(disks), "--closure", "elastic", "--width", "24", "--depth", "12", "--json"
    )
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["closure"] == "elastic" and doc["method"] == "elastic-splu"
    assert doc["stiffness_source"] == "uniform" and doc["zero_modes"] == 0
    assert doc["grains"] == 24 * 12 and not doc["square"]
    assert doc["residual"] < 1e-12 and doc["reaction_error"] < 1e-12
    assert all(p == 1 for p in doc["spread"]["peaks"][1:]) and doc["spread"]["slope"] > 0
    lib = respond(str(disks), 24, 12, closure="elastic").to_dict()
    widths = lib["spread"]["widths"]
    np.testing.assert_allclose(doc["spread"]["widths"], widths, rtol=1e-9, atol=1e-6)


def test_elastic_slab_summary(disks: Path, capsys) -> None:
    rc = main(["respond", str(disks), "--closure", "elastic", "--width", "24", "--depth", "12"])
    out = capsys.readouterr().out
    assert rc == 0 and "a single peak" in out and "closure elastic" in out


def test_rigid_closure_on_a_hyperstatic_array_names_the_elastic_one(disks: Path) -> None:
    proc = granstress("respond", str(disks), "--width", "8", "--depth", "4")
    assert proc.returncode == 2 and proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("granstress: error:")
    assert "--closure elastic gives the forces of compliant grains in this slab" in lines[0]


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--width", "8"], "depth: required for a slab (--closure elastic)"),
        (["--width", "8", "--depth", "4", "--method", "fft"], "method: not with --closure"),
        (["--width", "8", "--depth", "4", "--stream"], "stream: not with --closure"),
        (["--width", "8", "--depth", "4", "--no-prestress"], "no-prestress: not with --width"),
    ],
)
def test_bad_elastic_slab_options(disks: Path, extra: list[str], message: str, capsys) -> None:
    rc = main(["respond", str(disks), "--closure", "elastic", *extra])
    out, err = capsys.readouterr()
    assert rc == 2 and out == ""
    assert err.startswith(f"granstress: error: {message}"), err
    assert len(err.strip().splitlines()) == 1


def test_floppy_slab_gets_its_zero_modes(tmp_path: Path, capsys) -> None:
    path = tmp_path / "square.json"
    path.write_text(dumps_array(generate("square_disks")))
    rc = main(["respond", str(path), "--closure", "elastic", "--width", "6", "--depth", "3"])
    out, err = capsys.readouterr()
    assert rc == 2 and out == ""
    assert "the slab is floppy: its stiffness matrix has 3 zero modes" in err
    assert len(err.strip().splitlines()) == 1
