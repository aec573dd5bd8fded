"""Plot layer: every matplotlib figure of granstress.

matplotlib is imported lazily, inside the functions, so the library and the CLI
start without it. Each function follows ``plot(..., ax=None)``: draw into the given
axes, or make a figure (Agg canvas, no pyplot state) when ``ax`` is ``None``, and
return the axes.
"""
