"""Real packings: contact networks of periodic sphere and disk packings.

:mod:`~granstress.model.packings.spheres` builds a :class:`~granstress.model.array.PeriodicArray`
from centres and radii (periodic neighbour search, rattler removal, measured forces);
the other modules read simulation files (LAMMPS, HOOMD GSD, plain tables) and write
them back (LAMMPS data, VTK).
"""
