"""Supercells estimated before they are built: counts, measured memory, refusals."""

from __future__ import annotations

import subprocess
import tracemalloc

import numpy as np
import pytest
from clitools import ENV, granstress_command

from granstress.cli import main
from granstress.core.errors import InputError
from granstress.model.generators import disordered_supercell, generate, supercell_matrix
from granstress.model.sizes import supercell_estimate, translation_grid_points


def test_estimate_counts_copies_and_the_translation_grid() -> None:
    a = generate("honeycomb")
    S = supercell_matrix([30, 20], 2)
    est = supercell_estimate(a, S)
    assert "600 copies (1200 grains, 1800 contacts)" in est.what
    # the builder scans from -1 to d * S_ii + 1 along each axis
    assert translation_grid_points(S) == (2 * 30 + 3) * (2 * 20 + 3)
    sheared = np.array([[3, 1], [0, 2]])
    assert translation_grid_points(sheared) == (2 * 3 + 3) * (2 * 2 + 3)


@pytest.mark.parametrize(("name", "n"), [("square_disks", 60), ("fcc", 12)])
def test_estimate_is_close_to_the_measured_peak(name: str, n: int) -> None:
    a = generate(name)
    S = supercell_matrix([n] * a.dimension, a.dimension)
    est = supercell_estimate(a, S)
    tracemalloc.start()
    try:
        big = a.supercell(S)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert big.n_grains == n**a.dimension * a.n_grains
    assert 0.5 < peak / est.bytes < 1.5, (peak, est.bytes)


def test_a_supercell_that_cannot_fit_is_refused_before_allocating(monkeypatch) -> None:
    a = generate("square_disks")
    with pytest.raises(InputError) as info:
        a.supercell(supercell_matrix([100000, 100000], 2))
    message = str(info.value)
    assert message.startswith("supercell: a supercell of 1e+10 copies")
    assert "needs about" in message and "memory available" in message
    # the same through the disordered supercell of the ensembles
    with pytest.raises(InputError, match="1e\\+10 copies"):
        disordered_supercell(a, [100000, 100000], 0.01, seed=1)
    # and a limit lowered by the environment refuses a small one
    monkeypatch.setenv("GRANSTRESS_MEMORY_LIMIT", "1M")
    with pytest.raises(InputError, match="has 1 MiB of memory available"):
        a.supercell(supercell_matrix([200, 200], 2))
    monkeypatch.delenv("GRANSTRESS_MEMORY_LIMIT")
    assert a.supercell(supercell_matrix([200, 200], 2)).n_grains == 40000


def test_lattice_supercell_refusal_is_one_line(capsys) -> None:
    rc = main(["lattice", "square_disks", "--supercell", "100000", "100000"])
    out, err = capsys.readouterr()
    assert rc == 2 and out == ""
    assert err.count("\n") == 1 and "needs about" in err and "available" in err


@pytest.mark.slow
def test_lattice_supercell_of_ten_billion_grains_on_the_console_script() -> None:
    proc = subprocess.run(
        [*granstress_command(), "lattice", "square_disks", "--supercell", "100000", "100000"],
        capture_output=True,
        text=True,
        env=ENV,
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and "1e+10 grains" in lines[0] and "memory available" in lines[0]
    assert "Unable to allocate" not in proc.stderr
