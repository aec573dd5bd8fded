"""``granstress lattice NAME --supercell n m [l] --disorder A --disorder-seed S``."""

from __future__ import annotations

import numpy as np
import pytest

from granstress.cli import main
from granstress.model import generators as G
from granstress.model.io import loads_array
from granstress.periodic.analysis import analyze


def _lattice(argv, capsys) -> str:
    assert main(["lattice", *argv, "--compact"]) == 0
    return capsys.readouterr().out


def test_a_disordered_supercell_from_the_command_line(capsys):
    out = _lattice(
        ["triangular", "--seed", "2", "--supercell", "4", "5", "--disorder", "0.05"]
        + ["--disorder-seed", "9"],
        capsys,
    )
    arr = loads_array(out)
    base = G.triangular(seed=2)
    want = G.disordered_supercell(base, (4, 5), 0.05, 9)
    assert arr.names == want.names and arr.description == want.description
    for field in ("lattice", "centers", "points", "normals"):
        np.testing.assert_allclose(getattr(arr, field), getattr(want, field), atol=1e-14)
    np.testing.assert_array_equal(arr.between, want.between)
    assert arr.n_grains == 20
    u = (arr.centers - base.supercell(np.diag([4, 5])).centers) / base.length_scale
    assert 0 < np.max(np.abs(u)) <= 0.05
    assert "seed=9" in arr.description and "20 grains" in arr.description
    assert analyze(arr).class_ == "GL"
    # the same command gives the same file, another seed another one
    again = _lattice(
        ["triangular", "--seed", "2", "--supercell", "4", "5", "--disorder", "0.05"]
        + ["--disorder-seed", "9"],
        capsys,
    )
    other = _lattice(
        ["triangular", "--seed", "2", "--supercell", "4", "5", "--disorder", "0.05"]
        + ["--disorder-seed", "10"],
        capsys,
    )
    assert again == out and other != out


def test_supercell_without_disorder_is_the_exact_supercell(capsys):
    out = _lattice(["fcc", "--supercell", "2", "1", "2"], capsys)
    arr = loads_array(out)
    exact = G.fcc().supercell(np.diag([2, 1, 2]))
    np.testing.assert_allclose(arr.centers, exact.centers)
    assert arr.n_contacts == 4 * 6


def test_disordered_spheres_keep_branch_contacts(capsys):
    out = _lattice(
        ["cubic", "--shear", "0.2", "--supercell", "2", "2", "2", "--disorder", "0.1"]
        + ["--disorder-seed", "1"],
        capsys,
    )
    arr = loads_array(out)
    assert np.all(arr.is_sphere)
    lb = arr.branch_vectors
    cos = np.sum(lb * arr.normals, axis=1) / np.linalg.norm(lb, axis=1)
    assert np.max(np.abs(np.abs(cos) - 1)) < 1e-9


@pytest.mark.parametrize(
    ("argv", "where"),
    [
        (["triangular", "--supercell", "3"], "--supercell"),
        (["fcc", "--supercell", "2", "2"], "--supercell"),
        (["triangular", "--supercell", "2", "x"], "--supercell"),
        (["triangular", "--supercell", "0", "2"], "--supercell"),
        (["triangular", "--disorder", "0.1"], "--disorder-seed"),
        (["triangular", "--disorder-seed", "3"], "--disorder-seed"),
        (["triangular", "--disorder", "0.9", "--disorder-seed", "1"], "--disorder"),
        (["triangular", "--disorder", "abc", "--disorder-seed", "1"], "--disorder"),
        (["triangular", "--disorder", "0.1", "--disorder-seed", "-1"], "--disorder-seed"),
    ],
)
def test_errors_are_one_line_naming_the_option(argv, where, capsys):
    assert main(["lattice", *argv]) == 2
    cap = capsys.readouterr()
    assert cap.out == ""
    assert cap.err.startswith(f"granstress: error: {where}:")
    assert len(cap.err.strip().splitlines()) == 1
