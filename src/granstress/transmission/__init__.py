"""Transmission layer: finite slabs, their solvers, responses, continuum and dispersion."""

from granstress.transmission.slab import Slab, build_slab

__all__ = ["Slab", "build_slab"]
