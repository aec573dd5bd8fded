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
