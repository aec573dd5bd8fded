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


def __getattr__(name: str):  # noqa: ANN202 (PEP 562: imported on first use)
    target = _EXPORTS.get(name)
    if target is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    module, _, attr = target.partition(":")
    value = getattr(importlib.import_module(module), attr or name)
    globals()[name] = value
    return value


def __dir__():  # noqa: ANN202
    return sorted(set(globals()) | set(_EXPORTS))
