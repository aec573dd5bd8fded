"""Transmission layer: finite slabs, their loads, solvers, responses and rays, the
continuum point-load solution and the dispersion along the depth.

Modules, each importing only the ones before it: :mod:`.loads` -> :mod:`.slab` ->
:mod:`.dispersion` -> :mod:`.continuum` -> :mod:`.rays` -> :mod:`.slabresponse` ->
:mod:`.solvers` (one module per backend) -> :mod:`.stability` -> :mod:`.pointload`.
"""

from granstress.transmission.loads import Load, PointForce, UniformForce
from granstress.transmission.pointload import Law, Response, respond
from granstress.transmission.rays import Ray, RayMeasurement
from granstress.transmission.slab import Slab, build_slab
from granstress.transmission.slabresponse import CutProfile, SlabResponse, StreamResponse
from granstress.transmission.solvers import solve, stream
from granstress.transmission.stability import LayerChoice, stable_layer


def _present(module: str) -> bool:
    """Whether a module of this package is installed (checked without importing it)."""
    import os

    base = os.path.join(os.path.dirname(__file__), module.rpartition(".")[2])
    return os.path.exists(base + ".py") or os.path.exists(os.path.join(base, "__init__.py"))


#: Public names imported on first use: name -> ``"module"`` or ``"module:name"``.
_LAZY = {
    # ``granstress.transmission.modes`` is the module; its function is ``granstress.modes``
    "ModesResult": "granstress.transmission.modes",
}
_LAZY = {k: v for k, v in _LAZY.items() if _present(v.partition(":")[0])}

__all__ = [
    *_LAZY,
    "CutProfile",
    "LayerChoice",
    "Law",
    "Load",
    "PointForce",
    "Ray",
    "RayMeasurement",
    "Response",
    "Slab",
    "SlabResponse",
    "StreamResponse",
    "UniformForce",
    "build_slab",
    "respond",
    "solve",
    "stable_layer",
    "stream",
]


from granstress.core.lazy import lazy_attributes  # noqa: E402

__getattr__, __dir__ = lazy_attributes(globals(), _LAZY)
