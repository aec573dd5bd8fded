"""The worked example of docs/packings.md: a LAMMPS disk packing, imported, and its figure.

    .venv/bin/python docs/packings_example.py OUTDIR
    .venv/bin/python docs/packings_example.py --scaling OUTDIR

runs LAMMPS (the ``lammps`` extra) on a random bidisperse (1 : 1.4) packing of 400
soft disks in a tilted periodic box, minimises it with FIRE and writes
``OUTDIR/jammed.dump`` (positions and radii) and ``OUTDIR/jammed.contacts`` (``dump
local``: patom1 patom2 dist fx fy fz), then imports them with ``granstress import``
into ``OUTDIR/jammed.json`` and draws the contact network into
``OUTDIR/packing-network.png`` (line width proportional to the measured force,
rattlers grey). The figure of the page is ``OUTDIR = docs/figures``; the data files
are then removed.

``--scaling`` instead imports 20 such packings of 512 disks (packing fractions 0.85
to 0.93, four seeds each) and fits the excess coordination
``z - z_iso = 2 excess_contacts / N`` against the pressure of the measured forces,
``p = sum_c phi_c |l_c| / (d V)``: O'Hern et al. find ``z - z_iso ~ p^(1/2)`` for
harmonic repulsion.
"""

from __future__ import annotations

import ctypes
import os
import sys
from pathlib import Path

import numpy as np

LAMMPS_INPUT = """\
units lj
dimension 2
atom_style sphere
boundary p p p
region box prism 0 {L} 0 {L} -0.5 0.5 {tilt} 0 0
create_box 2 box
create_atoms 1 random {half} {seed} NULL
create_atoms 2 random {half} {seed2} NULL
set type 1 diameter 1.0
set type 2 diameter 1.4
pair_style harmonic/cut
pair_coeff 1 1 1.0 1.0
pair_coeff 1 2 1.0 1.2
pair_coeff 2 2 1.0 1.4
min_style fire
minimize 0.0 1e-13 200000 2000000
compute pl all property/local patom1 patom2 cutoff type
compute pf all pair/local dist fx fy fz cutoff type
dump d all custom 1 {dump} id type radius x y z
dump_modify d format float %.17g
dump l all local 1 {contacts} index c_pl[1] c_pl[2] c_pf[1] c_pf[2] c_pf[3] c_pf[4]
dump_modify l format float %.17g
run 0
"""


def run_lammps(folder: Path, n: int = 400, phi: float = 0.86, seed: int = 11) -> dict[str, Path]:
    """Write the LAMMPS dump and contact file of the example; returns their paths."""
    ctypes.CDLL(os.path.join(sys.prefix, "lib", "libmpi.so.12"), mode=ctypes.RTLD_GLOBAL)
    import lammps

    half = n // 2
    L = float(np.sqrt(half * np.pi / 4 * (1 + 1.4**2) / phi))
    paths = {"dump": folder / "jammed.dump", "contacts": folder / "jammed.contacts"}
    text = LAMMPS_INPUT.format(L=L, tilt=0.2 * L, half=half, seed=seed, seed2=seed + 1, **paths)
    lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    try:
        for line in text.splitlines():
            lmp.command(line)
    finally:
        lmp.close()
    return paths


def draw_network(array_file: Path, dump: Path, png: Path) -> None:
    """The contact network of an imported array over the grains of its dump file."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Circle, Polygon

    from granstress.model.io import load_array
    from granstress.model.packings.importing import load_packing

    arr = load_array(array_file)
    raw = load_packing(dump)
    L = arr.lattice
    kept = {str(v) for v in arr.source_ids}
    s = raw.positions @ np.linalg.inv(L)
    pos = (s - np.floor(s)) @ L
    fig, ax = plt.subplots(figsize=(5.6, 4.6))
    grains = [Circle(p, r) for p, r in zip(pos, raw.radii, strict=True)]
    colors = ["#d9d9d9" if str(i) in kept else "#9e9e9e" for i in raw.ids]
    hatch = ["" if str(i) in kept else "///" for i in raw.ids]
    pc = PatchCollection(grains, facecolor=colors, edgecolor="#7f7f7f", linewidth=0.4)
    ax.add_collection(pc)
    for p, r, h in zip(pos, raw.radii, hatch, strict=True):
        if h:
            ax.add_patch(Circle(p, r, fill=False, hatch=h, edgecolor="#616161", linewidth=0))
    start = arr.centers[arr.between[:, 0]]
    end = start + arr.branch_vectors
    f = arr.forces / arr.forces.mean()
    lines = LineCollection(
        np.stack([start, end], axis=1), linewidths=1.2 * f, colors="#b2182b", capstyle="round"
    )
    ax.add_collection(lines)
    cell = np.array([[0, 0], L[0], L[0] + L[1], L[1]])
    ax.add_patch(Polygon(cell, closed=True, fill=False, edgecolor="k", linewidth=1.0))
    lo = cell.min(axis=0) - 1.0
    hi = cell.max(axis=0) + 1.0
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_title(
        f"{arr.n_grains} disks on the backbone, {raw.positions.shape[0] - arr.n_grains} "
        f"rattlers (hatched), {arr.n_contacts} contacts",
        fontsize=10,
    )
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    fig.tight_layout()
    fig.savefig(png, dpi=100, metadata={"Software": None})
    plt.close(fig)
    from PIL import Image  # matplotlib's own dependency: a palette PNG is 4x smaller

    with Image.open(png) as im:
        small = im.convert("RGB").quantize(colors=64, method=Image.Quantize.MEDIANCUT)
    small.save(png, optimize=True)


def scaling(folder: Path) -> None:
    """Excess coordination against pressure over 20 LAMMPS packings, with the fit."""
    from granstress.model.packings.importing import import_packing

    rows = []
    for phi in (0.85, 0.86, 0.88, 0.90, 0.93):
        for seed in (1, 2, 3, 4):
            paths = run_lammps(folder, n=512, phi=phi, seed=seed)
            res = import_packing(paths["dump"], contacts=paths["contacts"])
            a = res.array
            lengths = np.linalg.norm(a.branch_vectors, axis=1)
            p = float(np.sum(a.forces * lengths) / (a.dimension * a.volume))
            dz = 2 * res.info.excess_contacts / res.info.grains
            rows.append((phi, seed, p, dz, res.info.rattlers))
            print(
                f"phi {phi:.2f} seed {seed}: p {p:.4g}, z - z_iso {dz:.4f}, "
                f"{res.info.rattlers} rattlers"
            )
    x = np.log([r[2] for r in rows])
    y = np.log([r[3] for r in rows])
    slope = np.polyfit(x, y, 1)[0]
    rng = np.random.default_rng(0)
    boot = [np.polyfit(x[k], y[k], 1)[0] for k in rng.integers(0, len(x), (2000, len(x)))]
    print(f"z - z_iso ~ p^a: a = {slope:.3f} +- {np.std(boot):.3f} (bootstrap over packings)")


def main(argv: list[str]) -> int:
    from granstress.cli import main as granstress

    study = bool(argv) and argv[0] == "--scaling"
    if study:
        argv = argv[1:]
    folder = Path(argv[0] if argv else ".")
    folder.mkdir(parents=True, exist_ok=True)
    if study:
        scaling(folder)
        return 0
    paths = run_lammps(folder)
    out = folder / "jammed.json"
    args = ["import", str(paths["dump"]), "--contacts", str(paths["contacts"]), "-o", str(out)]
    if granstress(args) != 0:
        return 1
    draw_network(out, paths["dump"], folder / "packing-network.png")
    if folder.resolve() == (Path(__file__).parent / "figures").resolve():
        for p in (*paths.values(), out):
            p.unlink()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
