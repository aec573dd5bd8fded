"""``granstress import``: real LAMMPS files in, arrays out; counts, forces, bad files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from packingfiles import fcc_crystal, hex_crystal, jammed_disks, run_lammps

from granstress.cli import main
from granstress.model.io import load_array

SQ2 = float(np.sqrt(2.0))


def run(capsys, *argv: str) -> tuple[int, str, str]:
    rc = main(["import", *argv])
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture(scope="module")
def jammed(tmp_path_factory) -> dict:
    return jammed_disks(tmp_path_factory.mktemp("jam"), n=96, seed=3, phi=0.86)


def test_json_counts_and_the_written_array(tmp_path: Path, capsys) -> None:
    files = fcc_crystal(tmp_path)
    out = tmp_path / "fcc.json"
    rc, text, err = run(
        capsys, str(files["dump"]), "-o", str(out), "--json", "--contacts", str(files["contacts"])
    )
    assert rc == 0, err
    report = json.loads(text)
    assert report["grains"] == 108 and report["rattlers"] == 0
    assert report["contacts"] == 648 and report["dimension"] == 3
    assert report["mean_coordination"] == 12.0
    assert report["isostatic_contacts"] == 3 * 107 + 1
    assert report["excess_contacts"] == 648 - 322
    assert report["force_balance_residual"] < 1e-9
    assert report["force_outside_self_stresses"] < 1e-9
    arr = load_array(out)
    assert arr.n_contacts == 648
    np.testing.assert_allclose(arr.radii, 0.5005)
    np.testing.assert_allclose(arr.forces, 1.0, rtol=1e-9)
    assert sorted(arr.source_ids) == list(range(1, 109))
    raw = json.loads(out.read_text())
    assert set(raw["grains"][0]) == {"name", "center", "radius", "source_id"}
    assert "force" in raw["contacts"][0]


def test_jammed_backbone_analysis_counts(tmp_path: Path, jammed: dict, capsys) -> None:
    """For a fixed periodic box the jammed backbone has rank d (N - 1)."""
    out = tmp_path / "jam.json"
    rc, text, err = run(
        capsys, str(jammed["dump"]), "--contacts", str(jammed["contacts"]), "-o", str(out), "--json"
    )
    assert rc == 0, err
    report = json.loads(text)
    N, C = report["grains"], report["contacts"]
    assert report["rattlers"] + N == 96
    assert report["force_outside_self_stresses"] < 1e-8
    assert main(["analyze", str(out), "--json", "--no-progress"]) == 0
    an = json.loads(capsys.readouterr().out)
    assert an["rank"] == 2 * (N - 1)
    assert an["self_stresses"] == C - 2 * (N - 1) == report["excess_contacts"] + 1
    assert an["zero_modes"] == 2  # the translations only: the backbone is rigid
    # without --json: a summary, and the same file
    out2 = tmp_path / "jam2.json"
    rc, text, err = run(
        capsys, str(jammed["dump"]), "--contacts", str(jammed["contacts"]), "-o", str(out2)
    )
    assert rc == 0 and "rattlers removed" in text
    assert out2.read_text() == out.read_text()


def test_friction_keeps_force_vectors(tmp_path: Path, capsys) -> None:
    files = hex_crystal(tmp_path)
    out = tmp_path / "rough.json"
    rc, text, err = run(
        capsys,
        str(files["dump"]),
        "--contacts",
        str(files["contacts"]),
        "--friction",
        "-o",
        str(out),
        "--json",
    )
    assert rc == 0, err
    report = json.loads(text)
    assert report["friction"] is True
    assert report["isostatic_contacts"] == -(-(24 * 3 - 2 + 1) // 2)
    arr = load_array(out)
    assert arr.friction.all() and arr.forces.shape == (72, 2)
    np.testing.assert_allclose(arr.normal_forces, 1.0, rtol=1e-9)


# ---------------------------------------------------------------------- bad files
def lammps_bad(folder: Path, kind: str) -> Path:
    """A LAMMPS dump with one defect, written by LAMMPS."""
    path = folder / f"{kind}.dump"
    boundary = "p p f" if kind == "nonperiodic" else "p p p"
    diameter = {"overlap": 5.0}.get(kind, 1.0)
    style = "atom" if kind == "columns" else "custom"
    fields = "" if kind == "columns" else "id type radius x y z"
    extra = "set atom 3 diameter 0.0" if kind == "zero" else ""
    run_lammps(
        f"""
units metal
atom_style sphere
boundary {boundary}
lattice fcc {SQ2!r}
region box block 0 2 0 2 0 2 units lattice
create_box 1 box
create_atoms 1 box
set type 1 diameter {diameter!r}
{extra}
dump d all {style} 1 {path} {fields}
run 0
"""
    )
    return path


@pytest.mark.parametrize(
    ("kind", "message"),
    [
        ("truncated", "file: truncated: frame 0 has 20 of 32 atoms lines"),
        ("columns", "columns: no radius or diameter column"),
        ("zero", "radius: must be positive and finite, got 0.0 for grain 3"),
        ("overlap", "radius: "),
        ("nonperiodic", "box: boundary 'ff' along z is not periodic"),
    ],
)
def test_bad_files_are_one_line_errors_and_write_nothing(
    tmp_path: Path, capsys, kind: str, message: str
) -> None:
    path = lammps_bad(tmp_path, "truncated" if kind == "truncated" else kind)
    if kind == "truncated":
        lines = path.read_text().splitlines()
        path.write_text("\n".join(lines[: 9 + 20]) + "\n")
    out = tmp_path / "out" / "x.json"
    out.parent.mkdir()
    rc, text, err = run(capsys, str(path), "-o", str(out), "--json")
    assert rc == 2
    assert text == ""
    assert err.startswith(f"granstress: error: {message}"), err
    assert err.count("\n") == 1
    assert not list(out.parent.iterdir())


def test_option_errors(tmp_path: Path, capsys) -> None:
    files = hex_crystal(tmp_path)
    cases = [
        (["--box", "1", "2"], "box: only for tables"),
        (["--frame", "3"], "frame: the dump has 1 frames"),
        (["--dimension", "2", "--format", "gsd"], "file: not a readable GSD file"),
        (["--contacts", str(tmp_path / "missing.dump")], "file: cannot read"),
    ]
    for extra, message in cases:
        rc, text, err = run(capsys, str(files["dump"]), "--json", *extra)
        assert rc == 2 and err.startswith(f"granstress: error: {message}"), (extra, err)
    rc, text, err = run(capsys, str(files["dump"]))
    assert rc == 2 and "-o: give the output file" in err
    with pytest.raises(SystemExit) as exc:
        main(["import", str(files["dump"]), "--gap", "-1", "--json"])
    assert exc.value.code == 2 and "--gap" in capsys.readouterr().err
