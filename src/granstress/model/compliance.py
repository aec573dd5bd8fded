"""Compliant contacts: stiffnesses from a pair law, radii and the contact geometry.

The rigid-grain statics of granstress needs no stiffness. Where the forces are not
determined by the statics (hyperstatic arrays), they follow from the displacements
of compliant grains, and every contact needs a stiffness. It comes from one of three
sources, reported by every output as ``stiffness_source``:

``law``
    the array carries an :class:`Interaction` (``U(r) = (eps / a) (1 - r / s)**a``
    for ``r < s = R_g + R_h``); the stiffness of a contact at centre distance ``r`` is

        k_n = d^2 U / dr^2 = (a - 1) (eps / s^2) (1 - r / s)**(a - 2),

    the force ``f = -dU/dr = (eps / s) (1 - r / s)**(a - 1)`` (compressive
    positive). Harmonic (``a = 2``): ``k_n = eps / s^2``; Hertz (``a = 5/2``):
    ``k_n = (3/2) (eps / s^2) (1 - r / s)**(1/2)``. Perfectly rough contacts get
    ``k_t = tangential_ratio * k_n``.
``file``
    the array carries per-contact stiffnesses (``stiffness`` in the file) and no law;
``uniform``
    neither: unit springs, ``k_n = k_t = 1``.

:func:`with_interaction` computes the law's stiffnesses of an array of spheres or
disks (radii needed) and attaches them with the record.
"""

from __future__ import annotations

import numpy as np

from granstress.core.errors import InputError
from granstress.model.array import PeriodicArray
from granstress.model.interaction import LAWS, Interaction

__all__ = [
    "LAWS",
    "STIFFNESS_SOURCES",
    "Interaction",
    "contact_stiffness",
    "law_forces",
    "law_stiffness",
    "overlaps",
    "pair_energy",
    "pair_force",
    "pair_stiffness",
    "stiffness_source",
    "with_interaction",
]

#: The values of ``stiffness_source``.
STIFFNESS_SOURCES = ("law", "file", "uniform")

#: Relative difference under which a stored stiffness agrees with its law.
LAW_AGREEMENT_RTOL = 1e-6


def pair_energy(r, s, interaction: Interaction) -> np.ndarray:
    """``U(r) = (eps / a) (1 - r / s)**a`` for ``r < s``, else 0."""
    a, eps = interaction.exponent, interaction.energy_scale
    delta = np.clip(1.0 - np.asarray(r, dtype=float) / np.asarray(s, dtype=float), 0.0, None)
    return eps / a * delta**a


def pair_force(r, s, interaction: Interaction) -> np.ndarray:
    """``f = -dU/dr = (eps / s) (1 - r / s)**(a - 1)`` (repulsive positive)."""
    a, eps = interaction.exponent, interaction.energy_scale
    s = np.asarray(s, dtype=float)
    delta = np.clip(1.0 - np.asarray(r, dtype=float) / s, 0.0, None)
    return eps / s * delta ** (a - 1.0)


def pair_stiffness(r, s, interaction: Interaction) -> np.ndarray:
    """``k = d^2 U / dr^2 = (a - 1) (eps / s^2) (1 - r / s)**(a - 2)`` for ``r < s``.

    At ``r = s`` exactly it is the one-sided limit (``eps / s^2`` for the harmonic
    law, 0 for ``a > 2``, infinite for ``a < 2``); beyond it 0.
    """
    a, eps = interaction.exponent, interaction.energy_scale
    s = np.asarray(s, dtype=float)
    delta = 1.0 - np.asarray(r, dtype=float) / s
    inside = np.where(delta > 0, delta, 1.0)
    k = (a - 1.0) * eps / s**2 * inside ** (a - 2.0)
    edge = (a - 1.0) * eps / s**2 if a == 2.0 else (0.0 if a > 2.0 else np.inf) + 0.0 * k
    return np.where(delta > 0, k, np.where(delta == 0, edge, 0.0))


def overlaps(array: PeriodicArray) -> tuple[np.ndarray, np.ndarray]:
    """Centre distances ``r`` and radii sums ``s`` of every contact, ``(C,)`` each.

    Raises
    ------
    InputError
        ``grains[i].radius`` when a grain in contact has no radius.
    """
    if array.radii is None:
        raise InputError("grains[].radius", "the interaction law needs the radius of every grain")
    missing = np.isnan(array.radii)
    if missing.any():
        i = int(np.flatnonzero(missing)[0])
        raise InputError(f"grains[{i}].radius", "the interaction law needs a radius for this grain")
    r = np.linalg.norm(array.branch_vectors, axis=1)
    s = array.radii[array.between[:, 0]] + array.radii[array.between[:, 1]]
    return r, s


def _law_values(array: PeriodicArray, interaction: Interaction) -> tuple[np.ndarray, np.ndarray]:
    """Law stiffness and force of every contact, refusing contacts the law leaves free."""
    r, s = overlaps(array)
    delta = 1.0 - r / s
    a = interaction.exponent
    free = delta < 0 if a == 2.0 else delta <= 0
    if free.any():
        c = int(np.flatnonzero(free)[0])
        raise InputError(
            f"contacts[{c}]",
            f"the grains do not overlap (centre distance {r[c]:.6g}, radii sum {s[c]:.6g}): "
            f"the {interaction.law} law gives this contact no stiffness",
        )
    return pair_stiffness(r, s, interaction), pair_force(r, s, interaction)


def law_stiffness(array: PeriodicArray, interaction: Interaction) -> np.ndarray:
    """Normal stiffness ``k_n`` of every contact under ``interaction``, ``(C,)``.

    Parameters
    ----------
    array : PeriodicArray
        Spheres or disks with radii.
    interaction : Interaction
        The pair law.

    Returns
    -------
    ndarray, shape (C,)

    Raises
    ------
    InputError
        Without radii, or for a contact whose grains do not overlap (no stiffness).
    """
    return _law_values(array, interaction)[0]


def law_forces(array: PeriodicArray, interaction: Interaction) -> np.ndarray:
    """Normal force ``f = -dU/dr`` of every contact under ``interaction`` (compressive
    positive), ``(C,)``."""
    return _law_values(array, interaction)[1]


def with_interaction(array: PeriodicArray, interaction: Interaction) -> PeriodicArray:
    """The array with ``interaction`` and the stiffnesses it gives attached.

    Parameters
    ----------
    array : PeriodicArray
        Spheres or disks with radii (every contact overlapping).
    interaction : Interaction
        The pair law.

    Returns
    -------
    PeriodicArray
        Same grains, contacts and forces; ``stiffness`` ``(k_n, k_t)`` per contact
        (``k_t = tangential_ratio * k_n`` for rough contacts) and ``interaction`` set.
    """
    kn = law_stiffness(array, interaction)
    k = np.stack([kn, np.where(array.friction, interaction.tangential_ratio * kn, np.nan)], axis=1)
    return PeriodicArray(
        array.lattice,
        array.names,
        array.centers,
        array.between,
        array.offsets,
        array.points,
        array.normals,
        array.friction,
        array.description,
        **array._extras(stiffness=k, interaction=interaction),
    )


def stiffness_source(array: PeriodicArray) -> str:
    """``"law"`` (an interaction record), ``"file"`` (stored stiffnesses) or ``"uniform"``."""
    if array.interaction is not None:
        return "law"
    if array.stiffness is not None:
        return "file"
    return "uniform"


def contact_stiffness(array: PeriodicArray) -> tuple[np.ndarray, str]:
    """The stiffnesses an analysis uses, ``(C, 2)`` (``k_n``, ``k_t``), and their source.

    With a law they are recomputed from it (and must agree with stored ones to
    :data:`LAW_AGREEMENT_RTOL`); otherwise the stored ones, or unit springs.

    Raises
    ------
    InputError
        ``contacts[c].stiffness`` when a stored value disagrees with the law.
    """
    source = stiffness_source(array)
    C = array.n_contacts
    if source == "law":
        law = with_interaction(array, array.interaction).stiffness
        if array.stiffness is not None:
            stored = array.stiffness
            both = np.isfinite(stored) & np.isfinite(law)
            diff = np.zeros_like(law)
            diff[both] = np.abs(stored[both] - law[both]) / law[both]
            bad = diff > LAW_AGREEMENT_RTOL
            if bad.any():
                c, j = (int(v) for v in np.argwhere(bad)[0])
                raise InputError(
                    f"contacts[{c}].stiffness",
                    f"{stored[c, j]:.6g} differs from the interaction law's {law[c, j]:.6g}",
                )
        return law, source
    if source == "file":
        return np.array(array.stiffness), source
    return np.stack([np.ones(C), np.where(array.friction, 1.0, np.nan)], axis=1), source
