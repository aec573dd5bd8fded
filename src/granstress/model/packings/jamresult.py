"""The result of the jamming protocol: a jammed packing and what was measured on it."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granstress.model.packings.softgrains import LAWS, SoftDisks, grain_volumes
from granstress.model.packings.spheres import (
    find_contacts,
    isostatic_contacts,
    rattler_threshold,
    remove_rattlers,
)

#: Energy scale eps of the pair energy (energies are in units of it).
ENERGY_SCALE = 1.0

#: Tangential over normal stiffness of frictional contacts (the LAMMPS engine's
#: ``k_t = 2/7 k_n``).
TANGENTIAL_RATIO = 2.0 / 7.0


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
        ``contacts - isostatic_contacts``: contacts above the isostatic count in a
        fixed periodic box (``d (grains - 1) + 1`` frictionless; the rough-grain count
        of :func:`~granstress.model.packings.spheres.isostatic_contacts` with friction).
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
    def exponent(self) -> float:
        """Exponent a of the pair energy ``U = (eps / a) (1 - r/s)**a`` (2 harmonic, 5/2 Hertz)."""
        return LAWS[self.law]

    @property
    def energy_scale(self) -> float:
        """Energy scale eps of the pair energy (the unit of energies: 1)."""
        return ENERGY_SCALE

    @property
    def interaction(self) -> dict[str, Any]:
        """The interaction of the grains: law name, exponent and energy scale."""
        return {"law": self.law, "exponent": self.exponent, "energy_scale": self.energy_scale}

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
            "interaction": self.interaction,
        }

    def to_array(self, description: str | None = None):
        """The backbone as a :class:`~granstress.model.array.PeriodicArray`, with its
        interaction record and the law's contact stiffnesses
        (:func:`~granstress.model.compliance.with_interaction`).

        Parameters
        ----------
        description : str, optional
            Free text; by default one naming the protocol and its parameters.

        Returns
        -------
        PeriodicArray
        """
        from granstress.model.compliance import with_interaction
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
        return with_interaction(array, self.interaction_record())

    def interaction_record(self):
        """The :class:`~granstress.model.interaction.Interaction` of the grains (the
        tangential ratio of frictional grains is the LAMMPS engine's ``k_t / k_n``)."""
        from granstress.model.interaction import Interaction

        ratio = TANGENTIAL_RATIO if self.friction else 1.0
        return Interaction(self.law, energy_scale=self.energy_scale, tangential_ratio=ratio)


def build_jam_result(
    *,
    positions: np.ndarray,
    radii: np.ndarray,
    box: float,
    i: np.ndarray,
    j: np.ndarray,
    branch: np.ndarray,
    force_vectors: np.ndarray,
    law: str,
    friction: float,
    target: float,
    iterations: int,
    minimisations: int,
    seed: int,
    polydispersity: float,
    seconds: float,
    engine: str,
) -> JamResult:
    """The one builder of a :class:`JamResult` from a final state, for every engine.

    Parameters
    ----------
    positions : ndarray, shape (N, d)
        Centres (wrapped into ``[0, L)`` here).
    radii : ndarray, shape (N,)
    box : float
    i, j : ndarray of int, shape (C,)
        Every touching pair (rattlers included).
    branch : ndarray, shape (C, d)
        From ``i`` to the image of ``j`` it touches.
    force_vectors : ndarray, shape (C, d)
        Force that ``i`` exerts on ``j`` (compressive: along ``branch``).
    law, friction, target, iterations, minimisations, seed, polydispersity, seconds, engine
        Recorded as given.

    Returns
    -------
    JamResult
        The backbone by the rattler rule of
        :func:`~granstress.model.packings.spheres.remove_rattlers` (d + 1 contacts
        frictionless, 2 rough), its contacts, the excess over
        :func:`~granstress.model.packings.spheres.isostatic_contacts`, the Love-Weber
        pressure, the residual and its round-off floor.
    """
    d = positions.shape[1]
    n = len(radii)
    L = float(box)
    rough = bool(friction)
    alpha = LAWS[law]
    xw = np.mod(positions, L)
    xw[xw >= L] = 0.0
    keep, live = remove_rattlers(n, i, j, rattler_threshold(d, rough))
    i, j, dx, fv = i[live], j[live], branch[live], force_vectors[live]
    images = np.rint((xw[i] + dx - xw[j]) / L).astype(np.int64)
    F = np.zeros((n, d))
    for a in range(d):
        F[:, a] = np.bincount(j, fv[:, a], minlength=n) - np.bincount(i, fv[:, a], minlength=n)
    nc = len(i)
    fmean = float(np.mean(np.linalg.norm(fv, axis=1))) if nc else 0.0
    res = float(np.max(np.abs(F)) / fmean) if fmean > 0 else 0.0
    r = np.linalg.norm(dx, axis=1)
    s = radii[i] + radii[j]
    ov = np.clip(1.0 - r / s, 0.0, None)
    nb = int(keep.sum())
    eps = np.finfo(float).eps
    k_max = float(np.max((alpha - 1.0) * ov ** (alpha - 2.0) / s**2)) if nc else 1.0
    z_max = int(np.max(np.bincount(np.concatenate([i, j]), minlength=n))) if nc else 0
    floor = eps * L * k_max * max(z_max, 1) / fmean if fmean > 0 else 0.0
    unit = dx / np.where(r > 0, r, 1.0)[:, None]
    normal = np.einsum("ij,ij->i", fv, unit)
    return JamResult(
        pressure=float(np.sum(np.einsum("ij,ij->i", dx, fv)) / (d * L**d)),
        target_pressure=float(target),
        packing_fraction=float(np.sum(grain_volumes(radii, d)) / L**d),
        grains=nb,
        rattlers=n - nb,
        contacts=nc,
        excess_contacts=nc - isostatic_contacts(nb, d, rough) if nb else 0,
        energy=float(np.sum(ov**alpha) / alpha),
        residual=res,
        roundoff_residual=float(floor),
        iterations=int(iterations),
        minimisations=int(minimisations),
        dimension=d,
        law=law,
        seed=int(seed),
        polydispersity=float(polydispersity),
        box=L,
        engine=engine,
        friction=float(friction),
        seconds=float(seconds),
        positions=xw,
        radii=np.array(radii, dtype=float),
        backbone=keep,
        pairs=np.stack([i, j], axis=1),
        images=images,
        forces=fv.copy() if rough else normal,
    )


def numpy_result(
    system: SoftDisks,
    x: np.ndarray,
    *,
    target: float,
    iterations: int,
    minimisations: int,
    law: str,
    seed: int,
    polydispersity: float,
    seconds: float,
    engine: str = "numba",
) -> JamResult:
    """The result of the built-in engines: the contacts by the search of imported
    packings (:func:`~granstress.model.packings.spheres.find_contacts`), the forces
    by the force law."""
    d = system.dimension
    L = system.box
    radii = system.radii
    xw = np.mod(x, L)
    xw[xw >= L] = 0.0
    i, j, off, dist = find_contacts(np.eye(d) * L, xw, radii, 0.0)
    branch = xw[j] + off * L - xw[i]
    s = radii[i] + radii[j]
    f = (1.0 - dist / s) ** (system.alpha - 1.0) / s
    fv = (f / dist)[:, None] * branch
    return build_jam_result(
        positions=xw,
        radii=radii,
        box=L,
        i=i,
        j=j,
        branch=branch,
        force_vectors=fv,
        law=law,
        friction=0.0,
        target=target,
        iterations=iterations,
        minimisations=minimisations,
        seed=seed,
        polydispersity=polydispersity,
        seconds=seconds,
        engine=engine,
    )
