"""External loads on a slab: point forces, uniform forces and their sums.

A :class:`Load` is pure data (no slab): :meth:`granstress.transmission.slab.Slab.point_load`,
:meth:`~granstress.transmission.slab.Slab.distributed_load` and
:meth:`~granstress.transmission.slab.Slab.gravity` build checked loads for a slab, and the
slab turns a load into right-hand sides.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Load", "PointForce", "UniformForce"]


@dataclass(frozen=True)
class PointForce:
    """One external force (and optional torque) on one grain of the slab.

    Attributes
    ----------
    force : tuple of float
        The force vector (d components).
    cell : tuple of int
        Lateral cell index (one index in 2D, two in 3D).
    layer : int
        Layer counted from the top (0 = top layer).
    grain : int
        Grain index in the cell.
    torque : tuple of float or None
        Optional external torque ((d^2-d)/2 components).
    """

    force: tuple[float, ...]
    cell: tuple[int, ...]
    layer: int = 0
    grain: int = 0
    torque: tuple[float, ...] | None = None


@dataclass(frozen=True)
class UniformForce:
    """The same force on one grain of every cell of some layers.

    Attributes
    ----------
    force : tuple of float
        Force on each loaded grain.
    grains : tuple of int
        Grain indices loaded in every cell.
    layers : tuple of int or None
        Layers (from the top) loaded; ``None`` means every layer.
    """

    force: tuple[float, ...]
    grains: tuple[int, ...]
    layers: tuple[int, ...] | None = None


@dataclass(frozen=True)
class Load:
    """An external load on a slab: a sum of point and uniform terms.

    Loads add (``a + b``) and scale (``2.0 * a``); the response is linear in the load.
    Build them with :meth:`Slab.point_load`, :meth:`Slab.distributed_load`,
    :meth:`Slab.gravity` or directly from :class:`PointForce` / :class:`UniformForce`.

    Attributes
    ----------
    points : tuple of PointForce
    uniform : tuple of UniformForce
    kind : str
        ``"point"``, ``"points"``, ``"distributed"``, ``"gravity"`` or ``"mixed"``.
    """

    points: tuple[PointForce, ...] = ()
    uniform: tuple[UniformForce, ...] = ()
    kind: str = "point"

    def __add__(self, other: Load) -> Load:
        if not isinstance(other, Load):
            return NotImplemented
        kind = self.kind if self.kind == other.kind else "mixed"
        if kind == "point":
            kind = "points"
        return Load(self.points + other.points, self.uniform + other.uniform, kind)

    def __mul__(self, c: float) -> Load:
        c = float(c)
        pts = tuple(
            PointForce(
                tuple(c * v for v in p.force),
                p.cell,
                p.layer,
                p.grain,
                None if p.torque is None else tuple(c * v for v in p.torque),
            )
            for p in self.points
        )
        uni = tuple(
            UniformForce(tuple(c * v for v in u.force), u.grains, u.layers) for u in self.uniform
        )
        return Load(pts, uni, self.kind)

    __rmul__ = __mul__

    def __neg__(self) -> Load:
        return self * -1.0

    def __sub__(self, other: Load) -> Load:
        if not isinstance(other, Load):
            return NotImplemented
        return self + (-other)

    @property
    def single_point(self) -> PointForce | None:
        """The point force when the load is exactly one point force, else ``None``."""
        if len(self.points) == 1 and not self.uniform:
            return self.points[0]
        return None

    def to_dict(self) -> dict:
        """JSON-ready description."""
        return {
            "kind": self.kind,
            "points": [
                {
                    "force": list(p.force),
                    "cell": list(p.cell),
                    "layer": p.layer,
                    "grain": p.grain,
                    **({"torque": list(p.torque)} if p.torque else {}),
                }
                for p in self.points
            ],
            "uniform": [
                {
                    "force": list(u.force),
                    "grains": list(u.grains),
                    "layers": None if u.layers is None else list(u.layers),
                }
                for u in self.uniform
            ],
        }
