"""LAMMPS dumps, data files and dump local contacts written by LAMMPS itself."""

from __future__ import annotations

import gzip
import itertools
from pathlib import Path

import numpy as np
import pytest
from packingfiles import fcc_crystal, hex_crystal, jammed_disks, run_lammps

from granstress.core.errors import InputError
from granstress.model.packings.importing import detect_format, import_packing, load_packing
from granstress.model.packings.lammps import box_from_bounds, read_data, read_dump, read_dump_local
from granstress.model.packings.spheres import find_contacts

SQ2 = float(np.sqrt(2.0))


def network(array) -> set[tuple]:
    """Contacts as (source id, source id, branch vector rounded), orientation-free."""
    out = set()
    for (g, h), v in zip(array.between, array.branch_vectors, strict=True):
        a, b = array.source_ids[g], array.source_ids[h]
        if (a, *(-v).round(6)) < (b, *v.round(6)):
            a, b, v = b, a, -v
        out.add((a, b, *(v.round(6) + 0.0)))
    return out


@pytest.fixture(scope="module")
def fcc(tmp_path_factory) -> dict:
    return fcc_crystal(tmp_path_factory.mktemp("fcc"))


@pytest.fixture(scope="module")
def hexagonal(tmp_path_factory) -> dict:
    return hex_crystal(tmp_path_factory.mktemp("hex"))


@pytest.fixture(scope="module")
def jammed(tmp_path_factory) -> dict:
    return jammed_disks(tmp_path_factory.mktemp("jam"))


def test_triclinic_bounding_box_is_converted(fcc: dict) -> None:
    """LAMMPS prints the bounding box of the prism; the cell comes back exactly."""
    raw = read_dump(fcc["dump"])
    a = 3 * SQ2
    np.testing.assert_allclose(
        raw.lattice, [[a, 0, 0], [SQ2, a, 0], [SQ2, -SQ2, a]], rtol=0, atol=1e-12
    )
    np.testing.assert_allclose(raw.origin, [0.0, 0.0, 0.0], atol=1e-12)
    # and the bounds as printed: xlo_bound = xlo + min(0, xy, xz, xy + xz), ...
    text = Path(fcc["dump"]).read_text().splitlines()
    rows = [[float(v) for v in text[k].split()] for k in (5, 6, 7)]
    assert rows[0][1] == pytest.approx(a + 2 * SQ2)  # xhi + max(0, xy, xz, xy + xz)
    assert rows[1][0] == pytest.approx(-SQ2)  # ylo + min(0, yz)
    lattice, _ = box_from_bounds(text[4][len("ITEM: BOX BOUNDS") :], rows)
    np.testing.assert_allclose(lattice, raw.lattice)


def test_fcc_dump_has_twelve_contacts_per_sphere(fcc: dict) -> None:
    res = import_packing(fcc["dump"])
    assert res.info.grains == fcc["grains"] == 108
    assert res.info.contacts == fcc["n_contacts"] == 648
    counts = np.bincount(res.array.between.ravel(), minlength=108)
    assert (counts == 12).all()
    np.testing.assert_allclose(np.linalg.norm(res.array.branch_vectors, axis=1), 1.0)
    assert res.array.source_ids is not None
    assert sorted(res.array.source_ids) == list(range(1, 109))


def test_dump_local_forces_are_compressive_and_balanced(fcc: dict) -> None:
    res = import_packing(fcc["dump"], contacts=fcc["contacts"])
    assert res.contact_entries == 648 and res.not_touching == 0
    phi = res.array.forces
    # gran/hooke: kn * overlap = 1000 * 1e-3 = 1, repulsive, so compressive: phi = +1
    np.testing.assert_allclose(phi, 1.0, rtol=1e-9)
    assert res.info.force_balance_residual < 1e-9
    assert network(res.array) == network(import_packing(fcc["dump"]).array)


def test_data_file_gives_the_same_network(fcc: dict) -> None:
    assert detect_format(fcc["data"]) == "lammps-data"
    raw = read_data(fcc["data"])
    np.testing.assert_allclose(raw.radii, 0.5005)
    a = import_packing(fcc["data"]).array
    b = import_packing(fcc["dump"]).array
    assert network(a) == network(b)


def test_gzip_dump(tmp_path: Path, fcc: dict) -> None:
    gz = tmp_path / "fcc.dump.gz"
    gz.write_bytes(gzip.compress(Path(fcc["dump"]).read_bytes()))
    plain = tmp_path / "fcc-dump-no-suffix"
    plain.write_bytes(gz.read_bytes())
    assert detect_format(plain) == "lammps-dump"
    assert import_packing(gz).info.contacts == 648
    assert import_packing(plain).info.contacts == 648


def test_2d_dump_and_data_in_a_tilted_box(hexagonal: dict) -> None:
    raw = load_packing(hexagonal["dump"])
    assert raw.dimension == 2
    np.testing.assert_allclose(raw.lattice, [[4.0, 0.0], [2.0, 3 * np.sqrt(3)]], atol=1e-12)
    for path in (hexagonal["dump"], hexagonal["data"]):
        res = import_packing(path)
        assert res.info.dimension == 2
        assert res.info.contacts == 72 == 3 * res.info.grains
        assert res.info.isostatic_contacts == 2 * 23 + 1
    with_forces = import_packing(hexagonal["dump"], contacts=hexagonal["contacts"])
    np.testing.assert_allclose(with_forces.array.forces, 1.0, rtol=1e-9)
    flat3d = import_packing(hexagonal["dump"], dimension=3, keep_rattlers=True)
    assert flat3d.info.dimension == 3


def test_jammed_packing_search_matches_lammps_neighbour_list(jammed: dict) -> None:
    """The periodic search and LAMMPS's pair list find the same contacts."""
    searched = import_packing(jammed["dump"], keep_rattlers=True)
    listed = import_packing(jammed["dump"], contacts=jammed["contacts"], keep_rattlers=True)
    assert network(searched.array) == network(listed.array)
    assert listed.info.force_balance_residual < 1e-8  # FIRE to 1e-13
    assert (listed.array.forces > 0).all()  # repulsive harmonic: all compressive
    # the backbone: every kept disk has at least d + 1 = 3 contacts
    backbone = import_packing(jammed["dump"], contacts=jammed["contacts"])
    counts = np.bincount(backbone.array.between.ravel(), minlength=backbone.info.grains)
    assert counts.min() >= 3
    assert backbone.info.grains + backbone.info.rattlers == 64
    assert backbone.info.excess_contacts >= 0  # jammed: at least isostatic
    assert backbone.raw.timestep == 100


def test_frames_and_matching_contact_frames(tmp_path: Path) -> None:
    paths = {k: tmp_path / f"two.{k}" for k in ("dump", "contacts")}
    run_lammps(
        f"""
units metal
atom_style sphere
boundary p p p
lattice fcc {SQ2!r}
region box prism 0 2 0 2 0 2 0 0 0 units lattice
create_box 1 box
create_atoms 1 box
set type 1 diameter 1.001
pair_style gran/hooke 1000.0 NULL 0.0 NULL 0.0 0
pair_coeff * *
comm_modify vel yes
compute pl all property/local patom1 patom2 cutoff radius
compute pf all pair/local dist fx fy fz cutoff radius
dump d all custom 5 {paths["dump"]} id radius xu yu zu
dump_modify d format float %.17g
dump l all local 5 {paths["contacts"]} index c_pl[1] c_pl[2] c_pf[1] c_pf[2] c_pf[3] c_pf[4]
dump_modify l format float %.17g
run 0
set type 1 diameter 0.9
run 5
"""
    )
    last = import_packing(paths["dump"], gap=0.2)
    first = import_packing(paths["dump"], frame=0)
    assert (last.raw.frame, last.raw.timestep, last.raw.frames) == (1, 5, 2)
    assert first.raw.timestep == 0 and first.info.contacts == 6 * 32
    np.testing.assert_allclose(last.raw.radii, 0.45)
    # the contact file's frame is the one at the dump frame's time step
    with_f = import_packing(paths["dump"], frame=0, contacts=paths["contacts"])
    assert with_f.info.contacts == 192
    np.testing.assert_allclose(with_f.array.forces, 1.0, rtol=1e-9)
    assert read_dump_local(paths["contacts"], timestep=5).atom1.size == 0
    with pytest.raises(InputError, match="frame: the dump has 2 frames"):
        import_packing(paths["dump"], frame=2)
    with pytest.raises(InputError, match="no frame at time step 7"):
        read_dump_local(paths["contacts"], timestep=7)


def test_search_at_scale_matches_brute_force_neighbours(jammed: dict) -> None:
    """find_contacts on the jammed packing equals an all-pairs minimum-image check."""
    raw = load_packing(jammed["dump"])
    i, j, off, dist = find_contacts(raw.lattice, raw.positions, raw.radii)
    L = raw.lattice
    found = set()
    x = raw.positions
    for a in range(len(x)):
        for b in range(a + 1, len(x)):
            s = (x[b] - x[a]) @ np.linalg.inv(L)
            n0 = -np.rint(s)
            for dn in np.ndindex(3, 3):
                n = n0 + np.array(dn) - 1
                if np.linalg.norm(x[b] + n @ L - x[a]) < raw.radii[a] + raw.radii[b]:
                    found.add((a, b))
    assert {(int(p), int(q)) for p, q in zip(i, j, strict=True)} == found
    assert len(i) == len(found)  # no pair twice (the cell is large enough)


def test_general_triclinic_dump_and_data(tmp_path: Path) -> None:
    """LAMMPS 'general triclinic' boxes: the cell vectors a, b, c are written as they are."""
    dump, data = tmp_path / "gen.dump", tmp_path / "gen.data"
    prim = np.array([[1.0, 0.2, 0.0], [0.3, 1.0, 0.1], [0.1, 0.2, 1.0]])
    rows = " ".join(f"a{k + 1} {' '.join(map(repr, prim[k].tolist()))}" for k in range(3))
    run_lammps(
        f"""
units metal
atom_style sphere
boundary p p p
lattice custom 1.0 {rows} basis 0 0 0 triclinic/general
create_box 1 NULL 0 3 0 3 0 3
create_atoms 1 box
set type 1 diameter 1.2
pair_style zero 1.0
pair_coeff * *
dump d all custom 1 {dump} id radius x y z
dump_modify d triclinic/general yes format float %.17g
run 0
write_data {data} triclinic/general
"""
    )
    # one sphere per primitive cell: its contacts are the lattice vectors shorter than 1.2
    n = np.array(list(itertools.product(range(-2, 3), repeat=3)))
    lengths = np.linalg.norm(n @ prim, axis=1)
    per_grain = int(np.count_nonzero((lengths > 0) & (lengths < 1.2)))
    for path in (dump, data):
        raw = load_packing(path)
        np.testing.assert_allclose(raw.lattice, 3 * prim, atol=1e-12)
        res = import_packing(path)
        assert res.info.grains == 27
        assert res.info.contacts == 27 * per_grain // 2


def test_large_blocks_parse_the_same_on_every_path(tmp_path: Path) -> None:
    """Blocks of 10^4 rows and more go through pyarrow's reader when they are plain
    single-space columns; padded columns fall back. Both give the same numbers."""
    rng = np.random.default_rng(4)
    n = 12000
    x = rng.uniform(0, 100, (n, 3))
    x[:, 2] = rng.uniform(0, 5, n)
    radii = rng.uniform(0.3, 0.5, n)
    head = (
        f"ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS pp pp pp\n"
        "0 100\n0 100\n0 5\nITEM: ATOMS id radius x y z\n"
    )
    plain = [
        f"{k + 1} {r!r} {a!r} {b!r} {c!r}"
        for k, (r, (a, b, c)) in enumerate(zip(radii.tolist(), x.tolist(), strict=True))
    ]
    padded = [line.replace(" ", "   ") + "  " for line in plain]
    out = []
    for name, rows in (("plain", plain), ("padded", padded)):
        path = tmp_path / f"{name}.dump"
        path.write_text(head + "\n".join(rows) + "\n")
        out.append(read_dump(path))
    for raw in out:
        np.testing.assert_array_equal(raw.positions, x)
        np.testing.assert_array_equal(raw.radii, radii)
        assert raw.ids == list(range(1, n + 1))
