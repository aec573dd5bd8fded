"""Damaged, inconsistent and hostile packing files: one-line refusals, bounded work.

Every file is written here (a simple cubic crystal of 64 spheres, six contacts
each, in LAMMPS's text formats) and damaged in one way; the readers must refuse it
with an :class:`~granstress.core.errors.InputError` naming the problem, and the
command line with that one line and exit code 2, before any large allocation.
"""

from __future__ import annotations

import gzip
import itertools
import os
import subprocess
from pathlib import Path

import gsd.hoomd
import numpy as np
import pytest
from clitools import ENV, granstress_command

from granstress.cli import main
from granstress.core.errors import InputError
from granstress.model.packings.importing import (
    MAX_LENGTH,
    import_packing,
    load_packing,
    search_estimate,
)
from granstress.model.packings.lammps import MAX_IMAGE
from granstress.model.packings.raw import (
    INPUT_LIMIT_VARIABLE,
    READ_CHUNK,
    RawPacking,
    read_text,
)

CELLS = list(itertools.product(range(4), repeat=3))


def dump_text(
    count: object = 64,
    rows: list[str] | None = None,
    flags: str = "pp pp pp",
    box: tuple[str, str, str] = ("0 4", "0 4", "0 4"),
    radius: float = 0.5005,
) -> str:
    """A LAMMPS text dump of the 4 x 4 x 4 simple cubic crystal (spacing 1)."""
    if rows is None:
        rows = [f"{k + 1} 1 {radius!r} {i} {j} {m}" for k, (i, j, m) in enumerate(CELLS)]
    head = [
        "ITEM: TIMESTEP",
        "0",
        "ITEM: NUMBER OF ATOMS",
        str(count),
        f"ITEM: BOX BOUNDS {flags}",
        *box,
        "ITEM: ATOMS id type radius x y z",
    ]
    return "\n".join(head + rows) + "\n"


def data_text(
    count: object = 64,
    rows: list[str] | None = None,
    box: str = "0 4 xlo xhi\n0 4 ylo yhi\n0 4 zlo zhi",
) -> str:
    """A LAMMPS data file (atom_style sphere, with image flags) of the same crystal."""
    if rows is None:
        rows = [f"{k + 1} 1 1.001 1 {i} {j} {m} 0 0 0" for k, (i, j, m) in enumerate(CELLS)]
    return (
        f"crystal\n\n{count} atoms\n1 atom types\n\n{box}\n\nAtoms # sphere\n\n"
        + "\n".join(rows)
        + "\n"
    )


def refused(path: Path, *words: str, **kwargs) -> str:
    """The message of the InputError of importing ``path``; checks it names ``words``."""
    with pytest.raises(InputError) as info:
        import_packing(path, **kwargs)
    message = str(info.value)
    assert "\n" not in message
    for w in words:
        assert w in message, message
    return message


def cli_refuses(capsys, *argv: str) -> str:
    """Run ``granstress import ARGV --json`` in-process: exit 2 and one line on stderr."""
    rc = main(["import", *argv, "--json"])
    out, err = capsys.readouterr()
    assert rc == 2, (rc, err)
    assert out == ""
    assert err.startswith("granstress: error: ") and err.count("\n") == 1, err
    return err


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


# ---------------------------------------------------------------------- the crystal
def test_the_undamaged_files_import(tmp_path: Path) -> None:
    for path in (write(tmp_path, "ok.dump", dump_text()), write(tmp_path, "ok.data", data_text())):
        res = import_packing(path)
        assert res.info.grains == 64 and res.info.contacts == 192
        assert (np.bincount(res.array.between.ravel(), minlength=64) == 6).all()


# ---------------------------------------------------------------------- counts and rows
def test_dump_with_fewer_rows_than_its_count(tmp_path: Path, capsys) -> None:
    rows = dump_text().splitlines()[9:]
    path = write(tmp_path, "short.dump", dump_text(64, rows[:60]))
    refused(path, "truncated", "60 of 64")
    # the same frame followed by blank lines or by another frame
    write(tmp_path, "blank.dump", dump_text(64, rows[:60]) + "\n" * 4)
    refused(tmp_path / "blank.dump", "line 70", "expected 6 columns")
    two = write(tmp_path, "two.dump", dump_text(64, rows[:60]) + dump_text())
    refused(two, "truncated", "frame 0", "60 of 64", frame=0)
    assert "truncated" in cli_refuses(capsys, str(path))


def test_dump_with_more_rows_than_its_count(tmp_path: Path) -> None:
    """A header of 60 atoms over 64 rows is not read as 60 grains."""
    rows = dump_text().splitlines()[9:]
    path = write(tmp_path, "long.dump", dump_text(60, rows))
    refused(path, "4 more atoms lines than its count", "NUMBER OF ATOMS 60")
    between = write(tmp_path, "between.dump", dump_text(60, rows) + dump_text())
    refused(between, "frame 0 has 4 more", frame=0)


def test_absurd_counts_are_refused_before_allocating(tmp_path: Path, capsys) -> None:
    for count in ("nan", "inf", "-3", "1e12", "", "64 65"):
        path = write(tmp_path, "count.dump", dump_text(count))
        with pytest.raises(InputError, match="line 4: the count must"):
            import_packing(path)
    huge = write(tmp_path, "huge.dump", dump_text(10**12))
    refused(huge, "truncated", "64 of 1000000000000")
    assert "1000000000000" in cli_refuses(capsys, str(huge))
    for count, words in [
        ("nan", "'N atoms' needs one non-negative integer, got nan"),
        ("inf", "got inf"),
        ("2.5", "got 2.5"),
        ("", "got nothing"),
        ("0", "0 atoms"),
    ]:
        refused(write(tmp_path, "count.data", data_text(count)), words)
    refused(write(tmp_path, "huge.data", data_text(10**12)), "64 of 1000000000000")


def test_ragged_rows_and_missing_columns(tmp_path: Path) -> None:
    rows = dump_text().splitlines()[9:]
    ragged = rows[:10] + ["11 1 0.5 1 2"] + rows[11:]
    refused(write(tmp_path, "r.dump", dump_text(64, ragged)), "line 20", "got 5")
    cut = [r.rsplit(" ", 1)[0] for r in rows]
    refused(write(tmp_path, "c.dump", dump_text(64, cut)), "line 10", "expected 6 columns")
    text = dump_text().replace("ITEM: ATOMS id type radius x y z", "ITEM: ATOMS id type x y z")
    refused(write(tmp_path, "nr.dump", text), "no radius or diameter column")
    drows = data_text().splitlines()[11:]
    ragged = drows[:5] + ["6 1 1 1 0 0"] + drows[6:]
    refused(write(tmp_path, "r.data", data_text(64, ragged)), "line 17", "got 6")
    extra = data_text(60, drows)
    refused(write(tmp_path, "x.data", extra), "more lines than the header's 60 atoms")


# ---------------------------------------------------------------------- boxes
@pytest.mark.parametrize(
    "flags",
    ["ff ff ff", "pp pp ff", "pp ff pp", "fm pp pp", "ss ss ss", "f p p", "ff ff", "pp pp", ""],
)
def test_non_periodic_boxes_are_refused(tmp_path: Path, flags: str) -> None:
    """Walls (``f``, ``s``, ``m``) on any axis, or boundaries not given for all three."""
    message = refused(write(tmp_path, "b.dump", dump_text(flags=flags)), "box")
    assert "not periodic" in message or "each of the 3 axes" in message


def test_non_periodic_box_on_the_command_line(tmp_path: Path, capsys) -> None:
    err = cli_refuses(capsys, str(write(tmp_path, "b.dump", dump_text(flags="pp ff pp"))))
    assert "boundary 'ff' along y is not periodic" in err


@pytest.mark.parametrize(
    ("box", "words"),
    [
        (("0 nan", "0 4", "0 4"), "finite"),
        (("0 inf", "0 4", "0 4"), "finite"),
        (("0 4", "0 4", "0"), "3 lines of 2 numbers"),
        (("0 4 1", "0 4", "0 4"), "3 lines of 2 numbers"),
        (("0 1e200", "0 1e200", "0 1e200"), "1e+200 is out of the range"),
        (("0 1e-200", "0 1e-200", "0 1e-200"), "1e-200 is out of the range"),
        (("-1e308 1e308", "0 4", "0 4"), "box"),
        (("0 4", "0 4", "0 1e-200"), "linearly dependent"),
    ],
)
def test_absurd_dump_boxes(tmp_path: Path, box: tuple, words: str) -> None:
    """Non-finite, short, overflowing (the search squares distances) or flat boxes."""
    refused(write(tmp_path, "b.dump", dump_text(box=box)), "box", words)


@pytest.mark.parametrize(
    ("box", "words"),
    [
        ("0 nan xlo xhi\n0 4 ylo yhi\n0 4 zlo zhi", "'xlo xhi' needs 2 finite numbers"),
        ("0 inf xlo xhi\n0 4 ylo yhi\n0 4 zlo zhi", "'xlo xhi' needs 2 finite numbers"),
        ("0 xlo xhi\n0 4 ylo yhi\n0 4 zlo zhi", "'xlo xhi' needs 2"),
        ("0 4 ylo yhi\n0 4 zlo zhi", "needs 'xlo xhi'"),
        ("0 4 xlo xhi\n0 4 ylo yhi\n0 4 zlo zhi\n0 xy xz yz", "'xy xz yz' needs 3"),
        ("1 0 0 avec\n0 1 bvec\n0 0 1 cvec", "'bvec' needs 3"),
        ("0 1e300 xlo xhi\n0 1e300 ylo yhi\n0 1e300 zlo zhi", "out of the range"),
    ],
)
def test_absurd_data_file_boxes(tmp_path: Path, box: str, words: str) -> None:
    refused(write(tmp_path, "b.data", data_text(box=box)), "box", words)


# ---------------------------------------------------------------------- image flags
@pytest.mark.parametrize("flag", ["0.5", "nan", "inf", "1e300", str(MAX_IMAGE + 1)])
def test_data_file_image_flags_must_be_integers(tmp_path: Path, flag: str) -> None:
    rows = data_text().splitlines()[11:]
    rows[3] = rows[3].rsplit(" ", 3)[0] + f" 0 {flag} 0"
    message = refused(write(tmp_path, "i.data", data_text(64, rows)), "line 15", "iy")
    assert repr(flag) in message


def test_integer_image_flags_unwrap_the_centres(tmp_path: Path) -> None:
    rows = data_text().splitlines()[11:]
    rows[3] = rows[3].rsplit(" ", 3)[0] + " 2 -1 0"
    raw = load_packing(write(tmp_path, "i.data", data_text(64, rows)))
    np.testing.assert_allclose(raw.positions[3], np.array(CELLS[3]) + [8, -4, 0])
    assert import_packing(tmp_path / "i.data").info.contacts == 192


def test_far_centres_are_refused(tmp_path: Path) -> None:
    rows = dump_text().splitlines()[9:]
    rows[0] = "1 1 0.5005 4e12 0 0"
    refused(write(tmp_path, "far.dump", dump_text(64, rows)), "particle 1", "box sizes")


# ---------------------------------------------------------------------- radii and the search
def test_a_huge_radius_is_refused_with_the_estimate_before_the_search(
    tmp_path: Path, capsys
) -> None:
    """One radius of 10^6 in a box of 4: 10^19 neighbours per grain, refused at once."""
    rows = dump_text().splitlines()[9:]
    rows[0] = "1 1 1000000.0 0 0 0"
    path = write(tmp_path, "r.dump", dump_text(64, rows))
    message = refused(path, "radius", "neighbours per grain", "particle 1", "1000000.0")
    assert "cutoff 2 r_max + gap = 2e+06" in message
    assert "neighbours per grain" in cli_refuses(capsys, str(path))


def test_search_estimate_counts_ghosts_and_neighbours() -> None:
    """On a simple cubic crystal the estimate's numbers are the geometric ones."""
    n = 10
    pos = np.array(list(itertools.product(range(n), repeat=3)), dtype=float)
    raw = RawPacking(np.eye(3) * n, np.zeros(3), pos, np.full(n**3, 0.75), list(range(n**3)),
                     None, None, 1, "table")  # fmt: skip
    est = search_estimate(raw)
    rc = 1.5
    assert f"{n**3 * (1 + 2 * rc / n) ** 3:.3g} ghost points" in est.what
    assert f"{4 / 3 * np.pi * rc**3:.3g} neighbours per grain" in est.what
    # memory and time grow with the cutoff
    wider = search_estimate(raw, gap=1.0)
    assert wider.bytes > est.bytes and wider.seconds > est.seconds
    with pytest.raises(InputError, match="neighbours per grain"):
        search_estimate(raw, gap=20.0)


def test_a_radius_beyond_the_representable_range(tmp_path: Path) -> None:
    rows = dump_text().splitlines()[9:]
    rows[5] = f"6 1 {MAX_LENGTH * 10!r} 0 1 1"
    refused(write(tmp_path, "r.dump", dump_text(64, rows)), "particle 6", "radius")


# ---------------------------------------------------------------------- GSD
def write_gsd(path: Path, pos: np.ndarray, box: list, dims: int) -> Path:
    with gsd.hoomd.open(str(path), mode="w") as traj:
        f = gsd.hoomd.Frame()
        f.configuration.box = box
        f.configuration.dimensions = dims
        f.particles.N = len(pos)
        f.particles.types = ["A"]
        f.particles.typeid = np.zeros(len(pos), dtype=np.uint32)
        f.particles.position = pos.astype(np.float32)
        f.particles.diameter = np.full(len(pos), 1.001, dtype=np.float32)
        traj.append(f)
    return path


def square_disks(n: int = 6) -> np.ndarray:
    pos = np.zeros((n * n, 3))
    pos[:, :2] = np.array(list(itertools.product(range(n), repeat=2)), dtype=float) - n / 2
    return pos


def test_2d_gsd_with_particles_off_the_plane(tmp_path: Path, capsys) -> None:
    pos = square_disks()
    ok = write_gsd(tmp_path / "ok.gsd", pos, [6, 6, 0, 0, 0, 0], 2)
    res = import_packing(ok)
    assert res.info.dimension == 2 and res.info.contacts == 72
    pos[7, 2] = 0.25
    bad = write_gsd(tmp_path / "z.gsd", pos, [6, 6, 0, 0, 0, 0], 2)
    refused(bad, "2D", "particle 7", "z = 0.25", "1 of 36")
    assert "off the plane" in cli_refuses(capsys, str(bad))


def test_gsd_with_a_non_finite_box(tmp_path: Path) -> None:
    path = write_gsd(tmp_path / "b.gsd", square_disks(), [6, np.nan, 0, 0, 0, 0], 2)
    refused(path, "box", "finite")


# ---------------------------------------------------------------------- bounded reading
def test_gzip_bomb_is_refused_at_the_input_limit(tmp_path: Path, monkeypatch, capsys) -> None:
    """64 MiB of spaces compressed to 64 KiB: refused after the limit, not read whole."""
    bomb = tmp_path / "bomb.dump.gz"
    with gzip.open(bomb, "wb", compresslevel=9) as fh:
        fh.write(b"ITEM: TIMESTEP\n")
        block = b" " * 2**20
        for _ in range(64):
            fh.write(block)
    assert bomb.stat().st_size < 2**20
    monkeypatch.setenv(INPUT_LIMIT_VARIABLE, "8M")
    with pytest.raises(InputError) as info:
        read_text(bomb)
    message = str(info.value)
    assert "more than 8 MiB of text after decompression" in message
    assert f"set {INPUT_LIMIT_VARIABLE}" in message
    assert "8 MiB" in cli_refuses(capsys, str(bomb))
    monkeypatch.setenv(INPUT_LIMIT_VARIABLE, "nonsense")
    with pytest.raises(InputError, match=f"{INPUT_LIMIT_VARIABLE}: must be a size"):
        read_text(bomb)


def test_plain_file_over_the_limit_is_refused_before_reading(tmp_path: Path, monkeypatch) -> None:
    path = write(tmp_path, "ok.dump", dump_text())
    monkeypatch.setenv(INPUT_LIMIT_VARIABLE, "1K")
    with pytest.raises(InputError, match="more than 1 KiB of text, the input limit"):
        load_packing(path)
    monkeypatch.setenv(INPUT_LIMIT_VARIABLE, "1M")
    assert load_packing(path).positions.shape == (64, 3)


def test_memory_estimate_of_reading_refuses_what_cannot_fit(tmp_path: Path, monkeypatch) -> None:
    path = write(tmp_path, "ok.dump", dump_text())
    monkeypatch.setenv("GRANSTRESS_MEMORY_LIMIT", "1K")
    with pytest.raises(InputError, match="reading 1.2.? KiB of text needs about"):
        read_text(path)


def test_zero_bytes_and_binary_input_are_not_text(tmp_path: Path) -> None:
    zeros = tmp_path / "zeros.dump"
    zeros.write_bytes(b"ITEM: TIMESTEP\n" + b"\0" * 1000)
    refused(zeros, "not a text file", "NUL byte at offset 15")
    gz = tmp_path / "zeros.dump.gz"
    gz.write_bytes(gzip.compress(zeros.read_bytes()))
    refused(gz, "NUL byte")
    broken = tmp_path / "broken.dump.gz"
    broken.write_bytes(gzip.compress(dump_text().encode())[:-20])
    refused(broken, "gzip")


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
def test_dev_zero_as_a_dump(capsys) -> None:
    with pytest.raises(InputError, match="NUL byte at offset 0"):
        import_packing("/dev/zero", "lammps-dump")
    assert "NUL byte" in cli_refuses(capsys, "/dev/zero", "--format", "lammps-dump")


# ---------------------------------------------------------------------- the real command
@pytest.mark.slow
def test_the_console_script_refuses_every_damaged_file_with_one_line(tmp_path: Path) -> None:
    """The installed ``granstress import`` on each damaged file: exit 2, one line."""
    rows = dump_text().splitlines()[9:]
    drows = data_text().splitlines()[11:]
    frac = list(drows)
    frac[3] = frac[3].rsplit(" ", 3)[0] + " 0.5 0 0"
    big = list(rows)
    big[0] = "1 1 1000000.0 0 0 0"
    pos = square_disks()
    pos[7, 2] = 0.25
    bomb = tmp_path / "bomb.dump.gz"
    bomb.write_bytes(gzip.compress(b"ITEM: TIMESTEP\n" + b" " * 2**24))
    cases = {
        write(tmp_path, "short.dump", dump_text(64, rows[:60])): "60 of 64",
        write(tmp_path, "ff.dump", dump_text(flags="ff ff ff")): "not periodic",
        write(tmp_path, "one.dump", dump_text(flags="pp ff ff")): "not periodic",
        write(tmp_path, "frac.data", data_text(64, frac)): "image flag ix",
        write_gsd(tmp_path / "z.gsd", pos, [6, 6, 0, 0, 0, 0], 2): "off the plane",
        write(tmp_path, "inf.data", data_text("inf")): "N atoms",
        write(tmp_path, "nan.dump", dump_text(box=("0 nan", "0 4", "0 4"))): "finite",
        write(tmp_path, "p.dump", dump_text(box=("0 1e200",) * 3)): "out of the range",
        write(tmp_path, "r.dump", dump_text(64, big)): "neighbours per grain",
        write(tmp_path, "t.dump", dump_text(10**12)): "64 of 1000000000000",
        bomb: "the input limit",
        Path("/dev/zero"): "NUL byte",
    }
    env = {**ENV, INPUT_LIMIT_VARIABLE: "4M"}
    for path, words in cases.items():
        extra = ["--format", "lammps-dump"] if path.name == "zero" else []
        proc = subprocess.run(
            [*granstress_command(), "import", str(path), "--json", *extra],
            capture_output=True,
            text=True,
            env=env,
            timeout=120,
        )
        assert proc.returncode == 2, (path.name, proc.stderr)
        assert proc.stdout == ""
        lines = proc.stderr.splitlines()
        assert len(lines) == 1 and lines[0].startswith("granstress: error: "), proc.stderr
        assert words in lines[0], (path.name, lines[0])


def test_a_table_needs_more_memory_per_byte_than_a_dump(tmp_path: Path, monkeypatch) -> None:
    """The memory estimate of reading uses each reader's own factor (tokens per row)."""
    rows = "\n".join(f"{i} {j} {m} 0.5005" for i, j, m in CELLS) + "\n"
    table = write(tmp_path, "t.txt", rows)
    dump = write(tmp_path, "t.dump", dump_text())
    # a memory limit (90% of it usable) above 6 times the dump's size but below 16
    # times the table's: the dump is read, the table refused with its estimate
    low = (6 * dump.stat().st_size + 2 * READ_CHUNK) / 0.9
    high = (16 * table.stat().st_size + 2 * READ_CHUNK) / 0.9
    assert low < high
    monkeypatch.setenv("GRANSTRESS_MEMORY_LIMIT", str(int((low + high) / 2)))
    assert load_packing(dump).positions.shape == (64, 3)
    with pytest.raises(InputError, match="reading .* of text needs about"):
        load_packing(table, box=[4, 4, 4])


@pytest.mark.parametrize("bad", ["inf", "nan", "1.5"])
def test_table_ids_must_be_finite_integers(tmp_path: Path, bad: str) -> None:
    rows = ["id x y z radius"] + [
        f"{bad if k == 2 else k + 1} {i} {j} {m} 0.5005" for k, (i, j, m) in enumerate(CELLS)
    ]
    table = write(tmp_path, "t.txt", "\n".join(rows) + "\n")
    refused(table, "id", "integers", box=[4, 4, 4])


def test_atoms_section_with_an_empty_style_comment(tmp_path: Path) -> None:
    """``Atoms #`` (a comment with no style) is read as atom_style sphere."""
    text = data_text().replace("Atoms # sphere", "Atoms #")
    assert import_packing(write(tmp_path, "e.data", text)).info.contacts == 192


@pytest.mark.parametrize("bad", ["1e308", "1.5", "inf"])
def test_atom_ids_must_be_exact_integers(tmp_path: Path, bad: str) -> None:
    rows = dump_text().splitlines()[9:]
    rows[2] = f"{bad} 1 0.5005 0 0 2"
    message = refused(write(tmp_path, "i.dump", dump_text(64, rows)), "id", "integers")
    assert repr(float(bad)) in message


def test_a_search_that_cannot_fit_is_refused_with_its_estimate(tmp_path: Path, monkeypatch) -> None:
    path = write(tmp_path, "ok.dump", dump_text())
    raw = load_packing(path)
    need = search_estimate(raw).bytes
    monkeypatch.setenv("GRANSTRESS_MEMORY_LIMIT", str(int(need)))  # 90% of it is usable
    # the reading fits (about 6 times 1.3 KB plus its buffers), the search does not
    monkeypatch.setattr("granstress.model.packings.raw.READ_CHUNK", 1024)
    refused(path, "file: the contact search of 64 grains", "needs about", "available")
