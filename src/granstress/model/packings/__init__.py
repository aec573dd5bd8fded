"""Real packings: contact networks of periodic sphere and disk packings.

:mod:`~granstress.model.packings.spheres` builds a :class:`~granstress.model.array.PeriodicArray`
from centres and radii (periodic neighbour search, rattler removal, measured forces);
the other modules read simulation files (LAMMPS, HOOMD GSD, plain tables) and write
them back (LAMMPS data, VTK).

The public names below are imported on first use (PEP 562), so that reading one
format does not load the others.
"""

#: Public name -> ``"module"`` (the same name there) or ``"module:name"``.
_EXPORTS = {
    "FORMATS": "granstress.model.packings.importing",
    "ImportResult": "granstress.model.packings.importing",
    "detect_format": "granstress.model.packings.importing",
    "import_packing": "granstress.model.packings.importing",
    "load_packing": "granstress.model.packings.importing",
    "RawPacking": "granstress.model.packings.raw",
    "JamResult": "granstress.model.packings.jamming",
    "jam": "granstress.model.packings.jamming",
    "PackingInfo": "granstress.model.packings.spheres",
    "sphere_packing": "granstress.model.packings.spheres",
    "write_lammps_data": "granstress.model.packings.export",
    "write_vtk_network": "granstress.model.packings.export",
}

__all__ = sorted(_EXPORTS)


from granstress.core.lazy import lazy_attributes  # noqa: E402

__getattr__, __dir__ = lazy_attributes(globals(), _EXPORTS)
