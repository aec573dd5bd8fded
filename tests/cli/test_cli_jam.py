"""``granstress jam``: the written array, the JSON report and one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from granstress.cli import main
from granstress.model.io import load_array


def run_main(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse errors
        rc = exc.code if isinstance(exc.code, int) else 1
    out, err = capsys.readouterr()
    return rc, out, err


BASE = ["jam", "--dimension", "2", "--grains", "48", "--pressure", "1e-3"]


def test_json_report_and_array(tmp_path: Path, capsys):
    out_file = tmp_path / "jam.json"
    rc, out, err = run_main([*BASE, "-o", str(out_file), "--json", "--seed", "3"], capsys)
    assert rc == 0, err
    report = json.loads(out)
    for key in (
        "pressure",
        "packing_fraction",
        "grains",
        "rattlers",
        "contacts",
        "excess_contacts",
    ):
        assert key in report
    assert report["grains"] + report["rattlers"] == 48
    assert abs(report["pressure"] / 1e-3 - 1) <= 1e-3
    array = load_array(out_file)
    assert array.n_grains == report["grains"]
    assert array.n_contacts == report["contacts"]
    assert report["excess_contacts"] == report["contacts"] - (2 * (report["grains"] - 1) + 1)
    # the file carries the measured normal forces, in force balance
    f = array.force_vectors
    F = np.zeros((array.n_grains, 2))
    np.add.at(F, array.between[:, 1], f)
    np.add.at(F, array.between[:, 0], -f)
    assert np.max(np.abs(F)) / np.mean(array.normal_forces) < 1e-9
    assert array.radii is not None


def test_options_reach_the_engine(tmp_path: Path, capsys):
    out_file = tmp_path / "h.json"
    argv = [*BASE, "-o", str(out_file), "--json", "--law", "hertz", "--polydispersity", "1.2"]
    rc, out, err = run_main(argv, capsys)
    assert rc == 0, err
    report = json.loads(out)
    assert report["law"] == "hertz" and report["polydispersity"] == 1.2
    radii = load_array(out_file).radii
    assert np.allclose(sorted(set(np.round(radii, 12))), [0.5, 0.6])


def test_summary_without_json(tmp_path: Path, capsys):
    rc, out, err = run_main([*BASE, "-o", str(tmp_path / "s.json")], capsys)
    assert rc == 0, err
    assert "granstress jam:" in out and "excess" not in err


def test_lammps_engine_and_friction(tmp_path: Path, capsys):
    out_file = tmp_path / "f.json"
    argv = [*BASE, "-o", str(out_file), "--json", "--engine", "lammps", "--friction", "0.4"]
    rc, out, err = run_main(argv, capsys)
    assert rc == 0, err
    report = json.loads(out)
    assert report["engine"] == "lammps" and report["friction"] == 0.4
    array = load_array(out_file)
    assert bool(array.friction.all())
    assert array.n_contacts == report["contacts"]


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--friction", "0.5"], "--engine lammps"),
        (["--law", "cubic"], "invalid choice"),
        (["--pressure", "2"], "pressure"),
        (["--pressure", "-1"], "positive"),
        (["--grains", "3"], "grains"),
        (["--polydispersity", "5"], "polydispersity"),
    ],
)
def test_bad_options_are_one_line_errors(tmp_path: Path, capsys, extra, needle):
    out_file = tmp_path / "bad.json"
    rc, out, err = run_main([*BASE, "-o", str(out_file), *extra], capsys)
    assert rc == 2
    assert out == ""
    assert needle in err
    assert len(err.strip().splitlines()) == 1
    assert not out_file.exists()
    assert list(tmp_path.iterdir()) == []


def test_output_must_be_json_and_in_an_existing_folder(tmp_path: Path, capsys):
    rc, out, err = run_main([*BASE, "-o", str(tmp_path / "x.txt")], capsys)
    assert rc == 2 and "json" in err
    rc, out, err = run_main([*BASE, "-o", str(tmp_path / "no" / "x.json")], capsys)
    assert rc == 2 and "does not exist" in err
    assert list(tmp_path.iterdir()) == []


def test_console_script_plain_progress(tmp_path: Path):
    # more than PLAIN_PROGRESS_GRAINS would be slow; lower the threshold in a subprocess
    code = (
        "import sys, granstress.cli.jam as j; j.PLAIN_PROGRESS_GRAINS = 10; "
        "from granstress.cli import main; sys.exit(main(sys.argv[1:]))"
    )
    out_file = tmp_path / "p.json"
    proc = subprocess.run(
        [sys.executable, "-c", code, *BASE, "-o", str(out_file), "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert "granstress jam: minimisation 1" in proc.stderr
    json.loads(proc.stdout)
    proc = subprocess.run(
        [sys.executable, "-c", code, *BASE, "-o", str(out_file), "--no-progress"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0 and proc.stderr == ""


@pytest.mark.parametrize("where", ["missing", "under_file", "folder", "proc"])
def test_output_path_is_checked_before_jamming(tmp_path: Path, capsys, where):
    # 10^9 grains would be refused by the memory estimate: the -o error comes first
    target = {
        "missing": tmp_path / "no" / "x.json",
        "under_file": tmp_path / "file.json" / "x.json",
        "folder": tmp_path / "dir.json",
        "proc": Path("/proc/granstress-jam.json"),
    }[where]
    (tmp_path / "file.json").write_text("{}")
    (tmp_path / "dir.json").mkdir()
    argv = ["jam", "--dimension", "2", "--grains", "1e9", "--pressure", "1e-3", "-o", str(target)]
    rc, out, err = run_main(argv, capsys)
    assert rc == 2 and out == ""
    assert err.startswith("granstress: error: -o:"), err
    assert len(err.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dir.json", "file.json"]


def test_output_mode_is_that_of_a_new_file(tmp_path: Path, capsys):
    import os
    import stat

    out_file = tmp_path / "m.json"
    old = os.umask(0o022)
    try:
        rc, out, err = run_main([*BASE, "-o", str(out_file)], capsys)
    finally:
        os.umask(old)
    assert rc == 0, err
    assert stat.S_IMODE(out_file.stat().st_mode) == 0o644


def test_huge_grain_count_is_refused_with_an_estimate(tmp_path: Path, capsys):
    out_file = tmp_path / "big.json"
    argv = ["jam", "--dimension", "2", "--grains", "1e9", "--pressure", "1e-3", "-o", str(out_file)]
    rc, out, err = run_main(argv, capsys)
    assert rc == 2 and out == ""
    assert "grains:" in err and "memory" in err and ("GiB" in err or "TiB" in err)
    assert len(err.strip().splitlines()) == 1
    assert not out_file.exists()


def test_pressure_below_the_floor_is_refused_with_the_reason(tmp_path: Path, capsys):
    out_file = tmp_path / "low.json"
    rc, out, err = run_main([*BASE[:-1], "1e-300", "-o", str(out_file)], capsys)
    assert rc == 2 and out == ""
    assert "pressure: must be at least" in err and "round-off" in err
    assert len(err.strip().splitlines()) == 1


def test_a_bound_of_the_search_ends_with_what_was_reached(tmp_path: Path, capsys):
    out_file = tmp_path / "b.json"
    rc, out, err = run_main([*BASE, "-o", str(out_file), "--max-minimisations", "1"], capsys)
    assert rc == 2 and out == ""
    assert "bound of 1 minimisations" in err and "reached p =" in err and "residual" in err
    assert len(err.strip().splitlines()) == 1
    assert not out_file.exists()


def test_output_carries_the_interaction_and_stiffness(tmp_path: Path, capsys):
    out_file = tmp_path / "i.json"
    rc, out, err = run_main([*BASE, "-o", str(out_file), "--law", "hertz", "--json"], capsys)
    assert rc == 0, err
    doc = json.loads(out_file.read_text())
    assert doc["interaction"]["law"] == "hertz"
    assert doc["interaction"]["exponent"] == 2.5
    array = load_array(out_file)
    assert array.interaction is not None and array.interaction.exponent == 2.5
    # the stiffness is the Hertz law's, d^2U/dr^2 = (3/2) (1/s^2) (1 - r/s)**(1/2)
    branch = (
        array.centers[array.between[:, 1]]
        + array.offsets @ array.lattice
        - array.centers[array.between[:, 0]]
    )
    s = array.radii[array.between[:, 0]] + array.radii[array.between[:, 1]]
    ov = 1 - np.linalg.norm(branch, axis=1) / s
    kn = np.asarray(array.stiffness)[:, 0]
    assert np.allclose(kn, 1.5 * np.sqrt(ov) / s**2, rtol=1e-9)
    assert json.loads(out)["interaction"] == {"law": "hertz", "exponent": 2.5, "energy_scale": 1.0}
