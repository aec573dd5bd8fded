"""granstress: statics of rigid-grain packings.

Layers: :mod:`~granstress.model` -> :mod:`~granstress.equilibrium` ->
:mod:`~granstress.analysis` -> finite slabs and continuum -> I/O, plotting, CLI.
"""

from .analysis import PeriodicAnalysis, analyze
from .errors import AnalysisError, GranstressError, InputError, SingularSystemError
from .model import ArrayBuilder, PeriodicArray
from .slab import Slab, build_slab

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
