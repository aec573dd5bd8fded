"""HOOMD-blue GSD files (read with the ``gsd`` package).

A frame's box is ``[Lx, Ly, Lz, xy, xz, yz]`` with *dimensionless* tilts: the cell
vectors are ``a1 = (Lx, 0, 0)``, ``a2 = (xy Ly, Ly, 0)``,
``a3 = (xz Lz, yz Lz, Lz)``, the box centred on the origin. A 2D frame
(``configuration.dimensions = 2``, ``Lz = 0``) gives a 2D packing. The radii are
half the particle diameters; the ids are the particle indices (HOOMD's tags).
HOOMD boxes are always periodic. A 2D frame whose particles are not all in the
plane z = 0 (within :data:`~granstress.model.packings.raw.FLAT_RTOL` of the box
size) is refused: it is not the 2D packing it claims to be.
"""

from __future__ import annotations

import os

import numpy as np

from granstress.core.errors import InputError
from granstress.model.packings.raw import FLAT_RTOL, RawPacking

__all__ = ["box_vectors", "read_gsd"]


def box_vectors(box) -> np.ndarray:
    """The 3 x 3 cell vectors (rows) of a HOOMD box ``[Lx, Ly, Lz, xy, xz, yz]``."""
    Lx, Ly, Lz, xy, xz, yz = (float(v) for v in box)
    return np.array([[Lx, 0.0, 0.0], [xy * Ly, Ly, 0.0], [xz * Lz, yz * Lz, Lz]])


def read_gsd(path: str | os.PathLike[str], frame: int | None = None) -> RawPacking:
    """One frame of a HOOMD GSD trajectory.

    Parameters
    ----------
    path : str or path-like
        The file.
    frame : int, optional
        Frame index, 0 the first, negative from the end; default the last.

    Returns
    -------
    RawPacking
        2D for a 2D frame, else 3D.

    Raises
    ------
    InputError
        Not a GSD file, truncated, no such frame, missing box.
    """
    import gsd.hoomd

    try:
        traj = gsd.hoomd.open(os.fspath(path), mode="r")
    except FileNotFoundError:
        raise InputError("file", f"cannot read {os.fspath(path)!r}: no such file") from None
    except Exception as exc:
        raise InputError("file", f"not a readable GSD file ({type(exc).__name__}: {exc})") from None
    with traj:
        n = len(traj)
        if n == 0:
            raise InputError("file", "the GSD file has no frames")
        k = -1 if frame is None else int(frame)
        if not -n <= k < n:
            raise InputError("frame", f"the file has {n} frames (0 to {n - 1}, or -1), got {k}")
        k %= n
        try:
            snap = traj[k]
        except Exception as exc:
            raise InputError(
                "file", f"frame {k} cannot be read ({type(exc).__name__}: {exc})"
            ) from None
        box = snap.configuration.box
        dims = int(snap.configuration.dimensions or 3)
        pos = np.asarray(snap.particles.position, dtype=float)
        diam = snap.particles.diameter
        step = snap.configuration.step
    N = pos.shape[0]
    if N == 0:
        raise InputError("file", f"frame {k} has no particles")
    if box is None:
        raise InputError("box", "the frame has no box")
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise InputError("position", f"frame {k}: positions must be N x 3, got shape {pos.shape}")
    try:
        L = box_vectors(box)
    except (TypeError, ValueError):
        raise InputError("box", f"frame {k}: the box must be 6 numbers, got {box!r}") from None
    if not np.all(np.isfinite(L)):
        raise InputError("box", f"frame {k}: the box must be finite numbers, got {list(box)}")
    radii = 0.5 * (np.ones(N) if diam is None else np.asarray(diam, dtype=float))
    if radii.shape != (N,):
        raise InputError("diameter", f"frame {k}: needs one diameter per particle ({N})")
    if dims not in (2, 3):
        raise InputError("dimensions", f"frame {k}: must be 2 or 3, got {dims}")
    if dims == 2:
        # a 2D frame: every z is 0 (HOOMD keeps 2D particles in the plane z = 0)
        z = pos[:, 2]
        scale = max(float(np.abs(L).max()), 1e-300)
        far = np.flatnonzero(~(np.abs(z) <= FLAT_RTOL * scale))
        if far.size:
            raise InputError(
                "position",
                f"frame {k} is 2D (configuration.dimensions = 2) but particle {int(far[0])} "
                f"has z = {float(z[far[0]])!r} ({far.size} of {N} particles off the plane "
                "z = 0)",
            )
        L2 = L[:2, :2]
        return RawPacking(
            lattice=L2,
            origin=-0.5 * L2.sum(axis=0),
            positions=np.ascontiguousarray(pos[:, :2]),
            radii=radii,
            ids=list(range(N)),
            timestep=None if step is None else int(step),
            frame=k,
            frames=n,
            format="gsd",
        )
    return RawPacking(
        lattice=L,
        origin=-0.5 * L.sum(axis=0),
        positions=pos,
        radii=radii,
        ids=list(range(N)),
        timestep=None if step is None else int(step),
        frame=k,
        frames=n,
        format="gsd",
    )
