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

__all__ = [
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
