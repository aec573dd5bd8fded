"""Packing files written by the real tools, for the tests of the packing readers.

LAMMPS runs here through its Python module (the ``lammps`` extra: the wheel with
MPICH, which must be loaded first); GSD files are written with the ``gsd`` package.
Every run is small (well under a second) and deterministic.
"""

from __future__ import annotations

import ctypes
import os
import sys
from pathlib import Path

import numpy as np

_MPI_LOADED = False


def lammps_instance():
    """A quiet LAMMPS instance (MPICH preloaded so that the wheel finds it)."""
    global _MPI_LOADED
    if not _MPI_LOADED:
        ctypes.CDLL(os.path.join(sys.prefix, "lib", "libmpi.so.12"), mode=ctypes.RTLD_GLOBAL)
        _MPI_LOADED = True
    import lammps

    return lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])


def run_lammps(commands: str) -> None:
    """Run a LAMMPS input (one command per line) and close the instance."""
    lmp = lammps_instance()
    try:
        for line in commands.strip().splitlines():
            if line.strip():
                lmp.command(line.strip())
    finally:
        lmp.close()


def _outputs(folder: Path, stem: str, gz: bool = False) -> dict[str, Path]:
    suffix = ".dump.gz" if gz else ".dump"
    return {
        "dump": folder / f"{stem}{suffix}",
        "data": folder / f"{stem}.data",
        "contacts": folder / f"{stem}.contacts",
    }


def _dumps(paths: dict[str, Path], every: int = 1, cutoff: str = "radius") -> str:
    return f"""
compute pl all property/local patom1 patom2 cutoff {cutoff}
compute pf all pair/local dist fx fy fz cutoff {cutoff}
dump d all custom {every} {paths["dump"]} id type radius x y z
dump_modify d format float %.17g
dump l all local {every} {paths["contacts"]} index c_pl[1] c_pl[2] c_pf[1] c_pf[2] c_pf[3] c_pf[4]
dump_modify l format float %.17g
"""


def fcc_crystal(folder: Path, cells: int = 3, overlap: float = 1e-3, gz: bool = False) -> dict:
    """fcc spheres (nearest neighbours at distance 1) in a triclinic LAMMPS box.

    The prism has the tilts xy = 1, xz = 1, yz = -1 (in cubic cells): the same crystal
    described by a sheared cell. Diameters ``1 + overlap``, so every nearest neighbour
    pair overlaps and carries the same repulsive force (gran/hooke). Returns the paths
    of the dump, data and dump local files and the expected counts.
    """
    paths = _outputs(folder, "fcc", gz)
    a = float(np.sqrt(2.0))
    run_lammps(
        f"""
units metal
atom_style sphere
boundary p p p
lattice fcc {a!r}
region box prism 0 {cells} 0 {cells} 0 {cells} 1 1 -1 units lattice
create_box 1 box
create_atoms 1 box
set type 1 diameter {1.0 + overlap!r}
set type 1 density 1.0
pair_style gran/hooke 1000.0 NULL 0.0 NULL 0.0 0
pair_coeff * *
comm_modify vel yes
{_dumps(paths)}
run 0
write_data {paths["data"]}
"""
    )
    n = 4 * cells**3
    return {**paths, "grains": n, "n_contacts": 6 * n, "dimension": 3}


def hex_crystal(folder: Path, nx: int = 4, ny: int = 3, overlap: float = 1e-3) -> dict:
    """A 2D triangular crystal of disks (distance 1) in a tilted LAMMPS box (xy = 2)."""
    paths = _outputs(folder, "hex")
    run_lammps(
        f"""
units metal
dimension 2
atom_style sphere
boundary p p p
lattice hex 1.0
region box prism 0 {nx} 0 {ny} -0.5 0.5 2 0 0 units lattice
create_box 1 box
create_atoms 1 box
set type 1 diameter {1.0 + overlap!r}
set type 1 density 1.0
pair_style gran/hooke 1000.0 NULL 0.0 NULL 0.0 0
pair_coeff * *
comm_modify vel yes
{_dumps(paths)}
run 0
write_data {paths["data"]}
"""
    )
    n = 2 * nx * ny
    return {**paths, "grains": n, "n_contacts": 3 * n, "dimension": 2}


def jammed_disks(folder: Path, n: int = 64, seed: int = 7, phi: float = 0.88) -> dict:
    """A disordered 2D bidisperse (1 : 1.4) packing of soft disks minimised by LAMMPS.

    Harmonic repulsion (``pair_style harmonic/cut``, cutoff = sum of the radii),
    random start, FIRE minimisation to a force tolerance of 1e-13: a jammed packing
    above the jamming density with its contact forces (``dump local``, ``cutoff
    type``). The box is tilted (xy = 0.2 L).
    """
    paths = _outputs(folder, "jammed")
    half = n // 2
    area = half * np.pi / 4 * (1.0 + 1.4**2)
    L = float(np.sqrt(area / phi))
    run_lammps(
        f"""
units lj
dimension 2
atom_style sphere
boundary p p p
region box prism 0 {L!r} 0 {L!r} -0.5 0.5 {0.2 * L!r} 0 0
create_box 2 box
create_atoms 1 random {half} {seed} NULL
create_atoms 2 random {n - half} {seed + 1} NULL
set type 1 diameter 1.0
set type 2 diameter 1.4
pair_style harmonic/cut
pair_coeff 1 1 1.0 1.0
pair_coeff 1 2 1.0 1.2
pair_coeff 2 2 1.0 1.4
min_style fire
minimize 0.0 1e-13 200000 2000000
reset_timestep 100
{_dumps(paths, cutoff="type")}
run 0
write_data {paths["data"]}
"""
    )
    return {**paths, "grains": n, "dimension": 2}
