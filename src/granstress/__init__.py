"""granstress: statics of rigid-grain packings.

One subpackage per layer; each imports only from the layers before it:

``core`` (errors, tolerances, linear algebra, JSON) -> ``model`` (arrays, generators,
file I/O) -> ``periodic`` (E(k), analysis, characteristics, closed forms) ->
``transmission`` (slabs, solvers, responses, continuum, dispersion) -> ``plot`` ->
``report`` -> ``cli``.

The main jobs are here, imported on first use (PEP 562, so that ``granstress.cli``
starts without loading numpy first and can handle an interrupt during start-up)::

    import granstress as gs

    res = gs.import_packing("dump.lammpstrj")   # or gs.load_array("array.json"), gs.jam(...)
    an = gs.analyze(res)                        # an array, an import or jam result, a path
    an.class_, an.characteristic_directions, an.to_dict()["measured_forces"]
    an.plot()                                   # the contact network, forces, rays
    gs.respond(res, width=32, depth=32)         # a point-loaded slab cut from it
    gs.bloch_scan(res.array, 8)                 # rigidity of the tiling

Every name of :data:`__all__` is public; so are the ``__all__`` of every subpackage.
"""

import os

#: Public name -> ``"module"`` (the same name there) or ``"module:name"``.
_EXPORTS = {
    # errors
    "AnalysisError": "granstress.core.errors",
    "GranstressError": "granstress.core.errors",
    "InputError": "granstress.core.errors",
    "SingularSystemError": "granstress.core.errors",
    # arrays and packings
    "ArrayBuilder": "granstress.model.array",
    "PeriodicArray": "granstress.model.array",
    "as_array": "granstress.model.inputs",
    "load_array": "granstress.model.io",
    "import_packing": "granstress.model.packings.importing",
    "jam": "granstress.model.packings.jamming",
    # periodic analyses
    "PeriodicAnalysis": "granstress.periodic.analysis",
    "analyze": "granstress.periodic.analysis",
    "bloch_scan": "granstress.periodic.bloch",
    "measured_forces": "granstress.periodic.forces",
    "elastic": "granstress.periodic.elastic",
    # transmission
    "Slab": "granstress.transmission.slab",
    "build_slab": "granstress.transmission.slab",
    "respond": "granstress.transmission.pointload",
    "modes": "granstress.transmission.modes",
    # ensembles
    "run_ensemble": "granstress.ensembles.runner:run",
    "load_spec": "granstress.ensembles.spec",
    "summarise": "granstress.ensembles.summary",
}

_HERE = os.path.dirname(__file__)


def _present(module: str) -> bool:
    """Whether the module's source is installed (checked without importing it, so
    that ``import granstress`` stays free of numpy)."""
    rel = module.split(".")[1:]
    base = os.path.join(_HERE, *rel)
    return os.path.exists(base + ".py") or os.path.exists(os.path.join(base, "__init__.py"))


# Names whose module is not there (yet) are left out of the public surface.
_EXPORTS = {k: v for k, v in _EXPORTS.items() if _present(v.partition(":")[0])}

__all__ = sorted(_EXPORTS)
__version__ = "0.1.0"


from granstress.core.lazy import lazy_attributes  # noqa: E402

__getattr__, __dir__ = lazy_attributes(globals(), _EXPORTS)
