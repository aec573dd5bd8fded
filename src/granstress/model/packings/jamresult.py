"""The result of the jamming protocol: a jammed packing and what was measured on it."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granstress.model.packings.softgrains import (
    SoftDisks,
    _max_stiffness,
    _scale,
    backbone_mask,
    grain_volumes,
)
from granstress.model.packings.spheres import isostatic_contacts


@dataclass(frozen=True)
class JamResult:
    """A jammed packing and what was measured on it.

    Attributes
    ----------
    pressure : float
        Pressure of the final state (Love-Weber stress of the contact forces).
    target_pressure : float
        The pressure asked for.
    packing_fraction : float
        Volume fraction of all grains, rattlers included.
    grains : int
        Grains in the backbone (rattlers removed).
    rattlers : int
        Grains removed as rattlers.
    contacts : int
        Contacts of the backbone.
    excess_contacts : int
        ``contacts - (d (grains - 1) + 1)``: contacts above the isostatic count of
        frictionless spheres in a fixed periodic box.
    energy : float
        Total pair energy (in units of eps).
    residual : float
        Largest net force on a backbone grain divided by the mean contact force.
    roundoff_residual : float
        The residual that round-off in the positions alone gives: machine epsilon
        times ``L`` times the largest contact stiffness times the largest coordination,
        over the mean contact force.
    iterations : int
        FIRE steps plus Newton steps, over every minimisation.
    minimisations : int
        Minimisations (pressure measurements) of the protocol.
    dimension, law, seed, polydispersity, engine : ...
        The inputs.
    box : float
        Side L of the periodic cubic box.
    friction : float
        Friction coefficient of the contacts (0: frictionless).
    seconds : float
        Wall-clock time.
    positions : ndarray, shape (N, d)
        Every grain's centre in ``[0, L)``, rattlers included.
    radii : ndarray, shape (N,)
    backbone : ndarray of bool, shape (N,)
        False for the rattlers.
    pairs : ndarray of int, shape (C, 2)
        Backbone contacts as grain indices into ``positions``.
    images : ndarray of int, shape (C, d)
        Periodic image of the second grain: its centre is ``positions[j] + images * L``.
    forces : ndarray, shape (C,)
        Normal contact forces, positive compressive.
    """

    pressure: float
    target_pressure: float
    packing_fraction: float
    grains: int
    rattlers: int
    contacts: int
    excess_contacts: int
    energy: float
    residual: float
    roundoff_residual: float
    iterations: int
    minimisations: int
    dimension: int
    law: str
    seed: int
    polydispersity: float
    box: float
    engine: str = "numpy"
    friction: float = 0.0
    seconds: float = 0.0
    positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)), repr=False)
    radii: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    backbone: np.ndarray = field(default_factory=lambda: np.zeros(0, bool), repr=False)
    pairs: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), int), repr=False)
    images: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), int), repr=False)
    forces: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)

    @property
    def isostatic_contacts(self) -> int:
        """Fewest contacts of a jammed backbone in a fixed box: d (grains - 1) + 1
        frictionless (the rough-grain count of
        :func:`~granstress.model.packings.spheres.isostatic_contacts` with friction)."""
        return isostatic_contacts(self.grains, self.dimension, bool(self.friction))

    @property
    def self_stresses(self) -> int:
        """contacts - d (grains - 1): the self-stresses of the backbone (rank d (N - 1))."""
        return self.contacts - self.dimension * (self.grains - 1)

    @property
    def mean_coordination(self) -> float:
        """2 contacts / grains of the backbone."""
        return 2.0 * self.contacts / self.grains if self.grains else 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready scalars (the arrays stay out; the packing itself is the array file)."""
        return {
            "pressure": self.pressure,
            "target_pressure": self.target_pressure,
            "packing_fraction": self.packing_fraction,
            "grains": self.grains,
            "rattlers": self.rattlers,
            "contacts": self.contacts,
            "excess_contacts": self.excess_contacts,
            "isostatic_contacts": self.isostatic_contacts,
            "mean_coordination": self.mean_coordination,
            "energy": self.energy,
            "residual": self.residual,
            "roundoff_residual": self.roundoff_residual,
            "iterations": self.iterations,
            "minimisations": self.minimisations,
            "dimension": self.dimension,
            "law": self.law,
            "seed": self.seed,
            "polydispersity": self.polydispersity,
            "friction": self.friction,
            "box": self.box,
            "engine": self.engine,
            "seconds": self.seconds,
        }

    def to_array(self, description: str | None = None):
        """The backbone as a :class:`~granstress.model.array.PeriodicArray`.

        Parameters
        ----------
        description : str, optional
            Free text; by default one naming the protocol and its parameters.

        Returns
        -------
        PeriodicArray
        """
        from granstress.model.packings.spheres import sphere_packing

        d = self.dimension
        keep = np.flatnonzero(self.backbone)
        new = np.full(len(self.radii), -1, dtype=np.int64)
        new[keep] = np.arange(len(keep))
        i, j = new[self.pairs[:, 0]], new[self.pairs[:, 1]]
        if description is None:
            description = (
                f"jammed {'disks' if d == 2 else 'spheres'} ({self.engine} engine): "
                f"{self.grains} grains, {self.law} law, p = {self.pressure:.4g}, "
                f"phi = {self.packing_fraction:.5f}, size ratio {self.polydispersity:g}, "
                f"seed {self.seed}" + (f", friction {self.friction:g}" if self.friction else "")
            )
        array, _info = sphere_packing(
            np.eye(d) * self.box,
            self.positions[keep],
            self.radii[keep],
            ids=[int(k) for k in keep],
            friction=bool(self.friction),
            keep_rattlers=True,
            contacts=(i, j, self.images),
            forces=self.forces,
            description=description,
        )
        return array


def _result(
    system: SoftDisks,
    x: np.ndarray,
    residual: float,
    target: float,
    iterations: int,
    minimisations: int,
    law: str,
    seed: int,
    polydispersity: float,
    seconds: float,
) -> JamResult:
    """Backbone, contacts and measurements of the final state."""
    d = system.dimension
    n = len(system.radii)
    L = system.box
    c = system.contacts(x)
    keep = backbone_mask(n, c["i"], c["j"], d)
    live = keep[c["i"]] & keep[c["j"]]
    cb = {k: v[live] for k, v in c.items()}
    xw = np.mod(x, L)
    xw[xw >= L] = 0.0
    i, j = cb["i"], cb["j"]
    images = np.rint((xw[i] + cb["dx"] - xw[j]) / L).astype(np.int64)
    F = system.net_forces(x, cb)
    F[~keep] = 0.0
    unit = _scale(cb)
    res = float(np.max(np.abs(F)) / unit) if unit > 0 else 0.0
    nb = int(keep.sum())
    nc = len(i)
    eps = np.finfo(float).eps
    k_max = _max_stiffness(system, cb)
    z_max = int(np.max(np.bincount(np.concatenate([i, j]), minlength=n))) if nc else 0
    floor = eps * L * k_max * max(z_max, 1) / unit if unit > 0 else 0.0
    phi = float(np.sum(grain_volumes(system.radii, d)) / L**d)
    return JamResult(
        pressure=system.pressure(cb),
        target_pressure=float(target),
        packing_fraction=phi,
        grains=nb,
        rattlers=n - nb,
        contacts=nc,
        excess_contacts=nc - (d * (nb - 1) + 1) if nb else 0,
        energy=system.energy(cb),
        residual=res,
        roundoff_residual=float(floor),
        iterations=int(iterations),
        minimisations=int(minimisations),
        dimension=d,
        law=law,
        seed=int(seed),
        polydispersity=float(polydispersity),
        box=float(L),
        seconds=float(seconds),
        positions=xw,
        radii=system.radii.copy(),
        backbone=keep,
        pairs=np.stack([i, j], axis=1),
        images=images,
        forces=cb["f"].copy(),
    )
