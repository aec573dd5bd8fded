"""granstress: statics of rigid-grain packings.

One subpackage per layer; each imports only from the layers before it:

``core`` (errors, tolerances, linear algebra, JSON) -> ``model`` (arrays, generators,
file I/O) -> ``periodic`` (E(k), analysis, characteristics, closed forms) ->
``transmission`` (slabs, solvers, responses, continuum, dispersion) -> ``plot`` ->
``report`` -> ``cli``.

The names below are imported on first use (PEP 562), so that ``granstress.cli`` starts
without loading numpy first and can handle an interrupt during start-up.
"""

import importlib

#: Public name -> module defining it.
_EXPORTS = {
    "AnalysisError": "granstress.core.errors",
    "GranstressError": "granstress.core.errors",
    "InputError": "granstress.core.errors",
    "SingularSystemError": "granstress.core.errors",
    "ArrayBuilder": "granstress.model.array",
    "PeriodicArray": "granstress.model.array",
    "PeriodicAnalysis": "granstress.periodic.analysis",
    "analyze": "granstress.periodic.analysis",
    "Slab": "granstress.transmission.slab",
    "build_slab": "granstress.transmission.slab",
}

__all__ = sorted(_EXPORTS)
__version__ = "0.1.0"


def __getattr__(name: str):  # noqa: ANN202 (no typing import at start-up)
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'granstress' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():  # noqa: ANN202
    return sorted(set(globals()) | set(_EXPORTS))
