"""Benchmark of ``granstress import``: ``python bench/import.py [--quick]``.

A random dense packing is generated and written as a LAMMPS text dump with a
triclinic box (a jittered lattice of polydisperse spheres or disks in the
rhombohedral / rhombic cell of fcc / triangular, so that every grain touches about
five to eight others; seeded), then imported stage by stage:

* ``read``: :func:`granstress.model.packings.importing.load_packing` (text parsing);
* ``search``: :func:`granstress.model.packings.spheres.find_contacts` (ghost images
  and a k-d tree, exact in the triclinic cell);
* ``sphere_packing``: the whole of
  :func:`~granstress.model.packings.spheres.sphere_packing` (its own search again,
  rattler removal, the validated array); ``import`` = ``read`` + ``sphere_packing``;
* ``json``: writing the array (compact JSON), up to 10^5 grains (beyond that the
  document alone is hundreds of MB).

The baseline, measured in the same run and on the same packing: the brute-force
all-pairs search (every pair, each of the 3^d nearest images, vectorised in blocks),
O(N^2), at the largest N it runs in seconds; the ratio is the k-d tree search's
speed-up at that N. Results go to ``bench/results-import.json``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "src"))

from granstress.model.io import dumps_array  # noqa: E402
from granstress.model.packings.export import lammps_box  # noqa: E402
from granstress.model.packings.importing import load_packing  # noqa: E402
from granstress.model.packings.spheres import find_contacts, sphere_packing  # noqa: E402


def dense_packing(n: int, d: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n^d grains on a jittered fcc (3D) / triangular (2D) lattice, polydisperse radii.

    Returns the cell (rows), the centres and the radii; nearest neighbours at
    distance about 1, radii 0.5 (1 + U(-0.02, 0.04)), jitter U(-0.02, 0.02).
    """
    rng = np.random.default_rng(seed)
    if d == 3:
        prim = np.array([[0.0, 1.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 0.0]]) / np.sqrt(2.0)
    else:
        prim = np.array([[1.0, 0.0], [0.5, np.sqrt(3) / 2]])
    idx = np.array(list(itertools.product(range(n), repeat=d)), dtype=float)
    pos = idx @ prim + rng.uniform(-0.02, 0.02, (n**d, d))
    radii = 0.5 * (1.0 + rng.uniform(-0.02, 0.04, n**d))
    return n * prim, pos, radii


def write_dump(path: Path, lattice: np.ndarray, pos: np.ndarray, radii: np.ndarray) -> None:
    """A LAMMPS text dump (triclinic bounding box, ``id radius x y z``, %.17g)."""
    d = lattice.shape[0]
    Q, U, box = lammps_box(lattice)
    x = pos @ Q.T
    if d == 2:
        box3 = np.zeros((3, 3))
        box3[:2, :2] = box
        box3[2, 2] = 1.0
        x = np.hstack([x, np.zeros((len(x), 1))])
        box = box3
    lx, ly, lz = (float(v) for v in (box[0, 0], box[1, 1], box[2, 2]))
    xy, xz, yz = (float(v) for v in (box[1, 0], box[2, 0], box[2, 1]))
    lo = min(0.0, xy, xz, xy + xz)
    hi = max(0.0, xy, xz, xy + xz)
    head = (
        f"ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{len(x)}\n"
        f"ITEM: BOX BOUNDS xy xz yz pp pp pp\n"
        f"{lo!r} {lx + hi!r} {xy!r}\n{min(0.0, yz)!r} {ly + max(0.0, yz)!r} {xz!r}\n"
        f"0.0 {lz!r} {yz!r}\nITEM: ATOMS id radius x y z\n"
    )
    table = np.column_stack([np.arange(1, len(x) + 1), radii, x])
    with open(path, "w") as fh:
        fh.write(head)
        np.savetxt(fh, table, fmt=["%d", "%.17g", "%.17g", "%.17g", "%.17g"])


def brute_force(lattice: np.ndarray, pos: np.ndarray, radii: np.ndarray) -> int:
    """Touching pairs counted over every pair and its 3^d nearest images (O(N^2))."""
    d = lattice.shape[0]
    inv = np.linalg.inv(lattice)
    s = pos @ inv
    s -= np.floor(s)
    x = s @ lattice
    shifts = np.array(list(itertools.product((-1, 0, 1), repeat=d))) @ lattice
    count = 0
    block = max(1, 2_000_000 // len(x))
    for a in range(0, len(x), block):
        xa = x[a : a + block]
        ra = radii[a : a + block]
        for sh in shifts:
            dist = np.linalg.norm(x[None, :, :] + sh - xa[:, None, :], axis=2)
            touch = dist < ra[:, None] + radii[None, :]
            ia = np.arange(a, a + len(xa))
            touch[ia - a, ia] = False  # a grain and itself (its images stay)
            count += int(np.count_nonzero(touch))
    return count // 2


def timed(fn):
    t = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t


def run_size(n: int, d: int, folder: Path, json_limit: int) -> dict:
    lattice, pos, radii = dense_packing(n, d, seed=n)
    path = folder / f"packing-{d}d-{n}.dump"
    write_dump(path, lattice, pos, radii)
    raw, t_read = timed(lambda: load_packing(path))
    (i, _j, _off, _dist), t_search = timed(
        lambda: find_contacts(raw.lattice, raw.positions, raw.radii)
    )
    (array, info), t_pack = timed(
        lambda: sphere_packing(raw.lattice, raw.positions, raw.radii, ids=raw.ids)
    )
    out = {
        "dimension": d,
        "grains": int(len(pos)),
        "contacts": int(i.size),
        "backbone": info.grains,
        "mean_coordination": info.mean_coordination,
        "read_s": t_read,
        "search_s": t_search,
        "sphere_packing_s": t_pack,
        "import_s": t_read + t_pack,
        "file_MB": path.stat().st_size / 1e6,
    }
    if len(pos) <= json_limit:
        _, out["json_s"] = timed(lambda: dumps_array(array, indent=None))
    path.unlink()
    return out


def baseline(n: int, d: int) -> dict:
    lattice, pos, radii = dense_packing(n, d, seed=n)
    pairs, t_brute = timed(lambda: brute_force(lattice, pos, radii))
    (i, *_), t_tree = timed(lambda: find_contacts(lattice, pos, radii))
    assert pairs == i.size, (pairs, i.size)
    return {
        "dimension": d,
        "grains": int(len(pos)),
        "contacts": pairs,
        "brute_force_s": t_brute,
        "kdtree_s": t_tree,
        "speedup": t_brute / t_tree,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="10^4 grains only")
    p.add_argument("--out", default=str(HERE / "results-import.json"))
    args = p.parse_args(argv)
    sizes = {3: [22, 100], 2: [100, 1000]}  # 10648, 10^6 ; 10^4, 10^6
    if args.quick:
        sizes = {3: [22], 2: [100]}
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for d, ns in sizes.items():
            for n in ns:
                rows.append(run_size(n, d, Path(tmp), json_limit=10**5))
                print(json.dumps(rows[-1]), flush=True)
    base = [baseline(12, 3), baseline(45, 2)]  # 1728 and 2025 grains
    for b in base:
        print(json.dumps(b), flush=True)
    print(f"\nload average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs\n")
    print(
        "| d | grains | contacts | read (s) | search (s) | sphere_packing (s) | import (s) "
        "| us/grain | json (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        js = f"{r['json_s']:.2f}" if "json_s" in r else "-"
        print(
            f"| {r['dimension']} | {r['grains']} | {r['contacts']} | {r['read_s']:.2f} | "
            f"{r['search_s']:.2f} | {r['sphere_packing_s']:.2f} | {r['import_s']:.2f} | "
            f"{1e6 * r['import_s'] / r['grains']:.1f} | {js} |"
        )
    print()
    print("| d | grains | brute force O(N^2) (s) | k-d tree search (s) | speed-up |")
    print("|---|---|---|---|---|")
    for b in base:
        print(
            f"| {b['dimension']} | {b['grains']} | {b['brute_force_s']:.2f} | "
            f"{b['kdtree_s']:.4f} | {b['speedup']:.0f}x |"
        )
    Path(args.out).write_text(
        json.dumps(
            {
                "machine": platform.platform(),
                "python": platform.python_version(),
                "cpus": os.cpu_count(),
                "load_average": os.getloadavg(),
                "sizes": rows,
                "baseline": base,
            },
            indent=2,
        )
        + "\n"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
