"""Plot layer: every matplotlib figure of granstress.

matplotlib is imported lazily, inside the functions, so the library and the CLI
start without it. Each function follows ``plot(..., ax=None)``: draw into the given
axes, or make a figure (Agg canvas, no pyplot state) when ``ax`` is ``None``, and
return the axes.

The public names below are imported on first use (PEP 562).
"""

#: Public name -> ``"module"`` (the same name there) or ``"module:name"``.
_EXPORTS = {
    "plot_array": "granstress.plot.arrays",
    "plot_analysis": "granstress.plot.arrays",
    "plot_network": "granstress.plot.network",
    "plot_bloch": "granstress.plot.bloch",
    "plot_modes": "granstress.plot.modes",
    "plot_ensemble": "granstress.plot.ensembles:plot",
    "plot_slab_network": "granstress.plot.slabs",
    "plot_profiles": "granstress.plot.slabs",
}

__all__ = sorted(_EXPORTS)


from granstress.core.lazy import lazy_attributes  # noqa: E402

__getattr__, __dir__ = lazy_attributes(globals(), _EXPORTS)
