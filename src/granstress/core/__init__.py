"""Foundation layer: named errors, tolerances and linear algebra, JSON conversion.

Every other layer imports from here; this layer imports nothing else of granstress.

The public names below are imported on first use (PEP 562): importing
:mod:`granstress.core.errors` does not load numpy.
"""

#: Public name -> ``"module"`` (the same name there) or ``"module:name"``.
_EXPORTS = {
    "AnalysisError": "granstress.core.errors",
    "GranstressError": "granstress.core.errors",
    "InputError": "granstress.core.errors",
    "SingularSystemError": "granstress.core.errors",
    "dumps": "granstress.core.serialize",
    "to_jsonable": "granstress.core.serialize",
    "RANK_RTOL": "granstress.core.linalg",
    "RankDecision": "granstress.core.linalg",
}

__all__ = sorted(_EXPORTS)


from granstress.core.lazy import lazy_attributes  # noqa: E402

__getattr__, __dir__ = lazy_attributes(globals(), _EXPORTS)
