"""Periodic layer: the Bloch matrix E(k) and what follows from it.

:mod:`~granstress.periodic.equilibrium` (E(k), dense or sparse),
:mod:`~granstress.periodic.analysis` (k = 0 and first-order analysis: self-stresses,
supported stresses, the law, the class), :mod:`~granstress.periodic.characteristics`
(stress-transmission rays), :mod:`~granstress.periodic.closedforms` (the paper's
closed forms), :mod:`~granstress.periodic.mohr` (eq. 16) and
:mod:`~granstress.periodic.compression`; :mod:`~granstress.periodic.classes` (what each
class means), :mod:`~granstress.periodic.forces` (measured forces),
:mod:`~granstress.periodic.bloch` (the Bloch scan).
"""

# closedforms and forces register the closed_form and measured_forces blocks of
# every analysis (PeriodicAnalysis.to_dict) when imported.
from granstress.periodic import closedforms as _closedforms  # noqa: F401
from granstress.periodic import forces as _forces  # noqa: F401
from granstress.periodic.analysis import PeriodicAnalysis, analyze


def _present(module: str) -> bool:
    """Whether a module of this package is installed (checked without importing it)."""
    import os

    base = os.path.join(os.path.dirname(__file__), module.rpartition(".")[2])
    return os.path.exists(base + ".py") or os.path.exists(os.path.join(base, "__init__.py"))


#: Public names imported on first use: name -> ``"module"`` or ``"module:name"``.
_LAZY = {
    "BlochScan": "granstress.periodic.bloch",
    "bloch_scan": "granstress.periodic.bloch",
    "Characteristics2D": "granstress.periodic.characteristics",
    "CharacteristicForm": "granstress.periodic.characteristics",
    "ClosedFormComparison": "granstress.periodic.closedforms",
    "closed_form_report": "granstress.periodic.closedforms",
    "compare_closed_form": "granstress.periodic.closedforms",
    "ClassMeaning": "granstress.periodic.classes",
    "CLASS_MEANINGS": "granstress.periodic.classes",
    "MeasuredForces": "granstress.periodic.forces",
    "measured_forces": "granstress.periodic.forces",
    # ``granstress.periodic.elastic`` is the module; its function is ``granstress.elastic``
    "ElasticResult": "granstress.periodic.elastic",
}
_LAZY = {k: v for k, v in _LAZY.items() if _present(v.partition(":")[0])}

__all__ = ["PeriodicAnalysis", "analyze", *_LAZY]


from granstress.core.lazy import lazy_attributes  # noqa: E402

__getattr__, __dir__ = lazy_attributes(globals(), _LAZY)
