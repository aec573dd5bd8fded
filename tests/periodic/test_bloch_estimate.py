"""The Bloch scan's estimate: what it counts, its refusal before any work, progress."""

from __future__ import annotations

import pytest

import granstress.periodic.bloch as bloch
from granstress.core.errors import InputError
from granstress.model.generators import generate, supercell_matrix
from granstress.periodic.bloch import bloch_scan, bloch_scan_estimate


def test_the_estimate_counts_one_point_of_every_pair_k_minus_k() -> None:
    """On a 4 x 4 grid, k = -k for the 4 points with 2 j = 0 mod 4: (16 + 4) / 2 = 10."""
    a = generate("square_disks")
    assert "10 wavevectors (4^2 grid" in bloch_scan_estimate(a, 4).what
    # 5 x 5: only k = 0 is its own opposite: (25 + 1) / 2
    assert "13 wavevectors" in bloch_scan_estimate(a, 5).what
    # 3D, 4^3: 8 self-conjugate points: (64 + 8) / 2
    assert "36 wavevectors (4^3 grid" in bloch_scan_estimate(generate("fcc"), 4).what


def test_dense_and_sparse_estimates_grow_with_the_cell() -> None:
    a = generate("square_disks")
    small = bloch_scan_estimate(a, 8)
    assert "dense SVDs of" in small.what
    big = a.supercell(supercell_matrix([20, 20], 2))
    sparse = bloch_scan_estimate(big, 8)
    assert "sparse LUs of" in sparse.what
    assert sparse.bytes > small.bytes and sparse.seconds > small.seconds
    forced = bloch_scan_estimate(big, 8, solver="dense")
    m, n = big.n_equations, big.n_unknowns
    assert forced.bytes >= 3 * 16 * m * n  # the dense E(k), its copy and workspace


def test_a_scan_that_cannot_fit_is_refused_before_any_point(monkeypatch) -> None:
    big = generate("square_disks").supercell(supercell_matrix([20, 20], 2))

    def no_work(*args, **kwargs):
        raise AssertionError("a point was computed before the refusal")

    monkeypatch.setattr(bloch, "_dense_values", no_work)
    monkeypatch.setattr(bloch, "_sparse_values", no_work)
    monkeypatch.setenv("GRANSTRESS_MEMORY_LIMIT", "10M")
    with pytest.raises(InputError) as info:
        bloch_scan(big, 16, solver="dense")
    message = str(info.value)
    assert message.startswith("bloch_scan: a Bloch scan of 130 wavevectors")  # (256 + 4) / 2
    assert "needs about" in message and "10 MiB of memory available" in message


def test_progress_reports_every_distinct_point() -> None:
    seen: list[tuple[str, float]] = []
    scan = bloch_scan(generate("square_disks"), 4, progress=lambda s, f: seen.append((s, f)))
    assert scan.grid == 4
    assert [s for s, _ in seen] == ["Bloch scan"] * 10
    fractions = [f for _, f in seen]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0


def test_analyze_refuses_the_scan_before_the_analysis(tmp_path, monkeypatch, capsys) -> None:
    """``analyze --bloch-scan`` of a scan that cannot fit: one line, exit 2, no analysis."""
    import granstress.cli.analyze as cli_analyze
    from granstress.cli import main
    from granstress.model.io import dumps_array

    big = generate("square_disks").supercell(supercell_matrix([20, 20], 2))
    path = tmp_path / "big.json"
    path.write_text(dumps_array(big))

    def no_analysis(*args, **kwargs):
        raise AssertionError("the analysis ran before the refusal")

    monkeypatch.setattr(cli_analyze, "analyze", no_analysis)
    monkeypatch.setenv("GRANSTRESS_MEMORY_LIMIT", "10M")
    rc = main(["analyze", str(path), "--bloch-scan", "16", "--solver", "dense"])
    out, err = capsys.readouterr()
    assert rc == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("granstress: error: --bloch-scan: ")
    assert "130 wavevectors" in err and "10 MiB of memory available" in err
