"""granstress: statics of rigid-grain packings.

One subpackage per layer; each imports only from the layers before it:

``core`` (errors, tolerances, linear algebra, JSON) -> ``model`` (arrays, generators,
file I/O) -> ``periodic`` (E(k), analysis, characteristics, closed forms) ->
``transmission`` (slabs, solvers, responses, continuum, dispersion) -> ``plot`` ->
``report`` -> ``cli``.
"""

from granstress.core.errors import AnalysisError, GranstressError, InputError, SingularSystemError
from granstress.model.array import ArrayBuilder, PeriodicArray
from granstress.periodic.analysis import PeriodicAnalysis, analyze
from granstress.transmission.slab import Slab, build_slab

__all__ = [
    "AnalysisError",
    "ArrayBuilder",
    "GranstressError",
    "InputError",
    "PeriodicAnalysis",
    "PeriodicArray",
    "SingularSystemError",
    "Slab",
    "analyze",
    "build_slab",
]
__version__ = "0.1.0"
