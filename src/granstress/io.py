"""Reading and writing periodic arrays (JSON contract of ``shared/spec/array-format.md``)."""

from __future__ import annotations

import json

from .model import PeriodicArray


def array_to_dict(array: PeriodicArray) -> dict:
    """The JSON-ready dict of an array, in the contract's field order."""
    return {
        "description": array.description,
        "dimension": array.dimension,
        "lattice": array.lattice.tolist(),
        "grains": [
            {"name": n, "center": c.tolist()}
            for n, c in zip(array.names, array.centers, strict=True)
        ],
        "contacts": [
            {
                "between": [array.names[g], array.names[h]],
                "offset": [int(v) for v in o],
                "point": p.tolist(),
                "normal": n.tolist(),
                "friction": bool(f),
            }
            for (g, h), o, p, n, f in zip(
                array.between, array.offsets, array.points, array.normals, array.friction,
                strict=True,
            )
        ],
    }


def dumps_array(array: PeriodicArray, indent: int | None = 2) -> str:
    """JSON text of an array."""
    return json.dumps(array_to_dict(array), indent=indent)
