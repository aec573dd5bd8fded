"""Generators of the periodic arrays of Ball & Grinev and of counting edge cases.

Every generator returns a :class:`~granstress.model.PeriodicArray`. Geometric
parameters are explicit arguments; random perturbations are drawn from
``numpy.random.default_rng(seed)`` and only when ``seed`` is given. With
``seed=None`` (the default) the array is the regular one: undistorted lattice,
contact points at the bond midpoints, and for aspherical grains a fixed,
deterministic pattern of normal tilts of amplitude ``normal_tilt``. Setting every
random amplitude to zero also gives the regular array, whatever the seed.

Lengths are in units of the nearest-neighbour distance of the regular array.

Arrays (``GENERATORS``):

===================== = ==================================== ===================================
name                  d grains, contacts                     class (engine)
===================== = ==================================== ===================================
``triangular``        2 1 aspherical frictionless, z = 6     GL; FPA iff Tr P = 0 (regular: FPA)
``fcc``               3 1 aspherical frictionless, z = 12    GL
``cubic``             3 1 frictionless sphere, z = 6 = 2d    FPA iff orthogonal, else GL
``honeycomb``         2 2 frictional, z = 3                  DL at c = 0, else GL
``diamond``           3 2 frictional, z = 4                  DL at c = 0, else mixed
``disks_triangular``  2 1 frictionless disk, z = 6 > 2d      hyperstatic
``square_aspherical`` 2 1 aspherical frictionless, z = 4 < 6 hypostatic
``square_disks``      2 1 frictionless disk, z = 4 = 2d      FPA iff orthogonal, else GL
===================== = ==================================== ===================================

:func:`disordered_supercell` (and :func:`disorder` for a cell already built) turns
any array into a genuinely disordered periodic cell of M grains: every grain and
contact of the big cell moved independently, by an amplitude per grain in units of
the primitive cell's length, whatever the size of the supercell.

:func:`granstress.periodic.compression.supports_compression` tells whether an
analysed array carries a compressive (negative-definite) macroscopic stress with
every contact pushing.

The modules: :mod:`~granstress.model.generators.onegrain` and
:mod:`~granstress.model.generators.twograin` (the arrays),
:mod:`~granstress.model.generators.registry` (names, parameters, :func:`generate`),
:mod:`~granstress.model.generators.supercells` (supercells and disorder),
:mod:`~granstress.model.generators.parameters` (parameter descriptions and checks) and
:mod:`~granstress.model.generators.geometry` (the geometry kit). Every public name is
importable from this package.
"""

from __future__ import annotations

from granstress.model.generators.geometry import balance_normals, one_grain_array
from granstress.model.generators.onegrain import (
    FCC_LATTICE,
    FCC_OFFSETS,
    TRIANGULAR_LATTICE,
    TRIANGULAR_OFFSETS,
    cubic,
    disks_triangular,
    fcc,
    square_aspherical,
    square_disks,
    triangular,
)
from granstress.model.generators.parameters import Parameter
from granstress.model.generators.registry import DIMENSIONS, GENERATORS, PARAMETERS, generate
from granstress.model.generators.supercells import (
    MAX_DISORDER,
    disorder,
    disordered_supercell,
    supercell_matrix,
)
from granstress.model.generators.twograin import (
    DIAMOND_B,
    DIAMOND_LATTICE,
    DIAMOND_OFFSETS,
    HONEYCOMB_B,
    HONEYCOMB_LATTICE,
    HONEYCOMB_OFFSETS,
    diamond,
    honeycomb,
    intracell_displacement,
)

__all__ = [
    "DIAMOND_B",
    "DIAMOND_LATTICE",
    "DIAMOND_OFFSETS",
    "DIMENSIONS",
    "FCC_LATTICE",
    "FCC_OFFSETS",
    "GENERATORS",
    "HONEYCOMB_B",
    "HONEYCOMB_LATTICE",
    "HONEYCOMB_OFFSETS",
    "MAX_DISORDER",
    "PARAMETERS",
    "TRIANGULAR_LATTICE",
    "TRIANGULAR_OFFSETS",
    "Parameter",
    "balance_normals",
    "cubic",
    "diamond",
    "disks_triangular",
    "disorder",
    "disordered_supercell",
    "fcc",
    "generate",
    "honeycomb",
    "intracell_displacement",
    "one_grain_array",
    "square_aspherical",
    "square_disks",
    "supercell_matrix",
    "triangular",
]
