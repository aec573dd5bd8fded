"""Realisations of an ensemble: what each one is, its seed, and its computation.

A realisation is fixed by (family seed, family name, parameters, index): its seed
is drawn from a :class:`numpy.random.SeedSequence` whose entropy is the family
seed and a SHA-256 of the canonical JSON of the rest (never Python's ``hash``,
which changes between processes), so the same spec gives the same arrays in any
process, on any worker, in any order.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import time
from dataclasses import dataclass, field
from itertools import product
from typing import Any

import numpy as np

from granstress.core.errors import InputError
from granstress.ensembles.mechanism import mechanism
from granstress.ensembles.spec import JAMMING_MODULE, Jammed, PerturbedSupercell, Spec
from granstress.model import generators
from granstress.model.array import PeriodicArray
from granstress.model.io import array_from_dict
from granstress.periodic.analysis import analyze

#: Solver of every analysis of an ensemble.
SOLVER = "auto"


def _canonical_json(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"))


def realisation_seed(family_seed: int, family: str, params: dict[str, Any], index: int) -> int:
    """The seed of one realisation (a non-negative int below 2**63).

    Parameters
    ----------
    family_seed : int
        The family's ``seed``.
    family : str
        The family's name.
    params : dict
        The realisation's parameters (JSON values).
    index : int
        Its index within the parameter group.

    Returns
    -------
    int
    """
    digest = hashlib.sha256(_canonical_json([family, params, index]).encode()).digest()
    words = np.frombuffer(digest, dtype="<u4").astype(np.uint64)
    ss = np.random.SeedSequence([int(family_seed), *(int(w) for w in words)])
    hi, lo = (int(x) for x in ss.generate_state(2, np.uint32))
    return ((hi << 32) | lo) & (2**63 - 1)


def _tag(v: Any) -> str:
    if isinstance(v, list):
        return "x".join(str(x) for x in v)
    return f"{v:g}" if isinstance(v, float) else str(v)


@dataclass(frozen=True)
class Realisation:
    """One member of an ensemble.

    Attributes
    ----------
    id : str
        ``family:parameters:index`` (``tri:10x10:a0.02:3``), unique in the spec.
    family : str
    kind : str
    params : dict
        ``{"supercell": [n, m], "amplitude": A}`` or ``{"grains": N, "pressure": p}``.
    index : int
    seed : int
    """

    id: str
    family: str
    kind: str
    params: dict[str, Any] = field(hash=False)
    index: int
    seed: int


def _groups(f: PerturbedSupercell | Jammed) -> list[dict[str, Any]]:
    if isinstance(f, PerturbedSupercell):
        return [
            {"supercell": list(s), "amplitude": float(a)}
            for s, a in product(f.supercells, f.amplitudes)
        ]
    return [{"grains": int(n), "pressure": float(p)} for n, p in product(f.grains, f.pressures)]


def _id(family: str, params: dict[str, Any], index: int) -> str:
    letters = {"supercell": "", "amplitude": "a", "grains": "N", "pressure": "p"}
    return ":".join([family, *(letters[k] + _tag(v) for k, v in params.items()), str(index)])


def realisations(spec: Spec) -> list[Realisation]:
    """Every realisation of the spec, family by family, group by group, index by index.

    Parameters
    ----------
    spec : Spec

    Returns
    -------
    list of Realisation
    """
    out = []
    for f in spec.families:
        for params in _groups(f):
            for i in range(f.realisations):
                out.append(
                    Realisation(
                        _id(f.name, params, i),
                        f.name,
                        f.kind,
                        params,
                        i,
                        realisation_seed(f.seed, f.name, params, i),
                    )
                )
    return out


@dataclass(frozen=True)
class Task:
    """What a worker needs to compute one realisation (picklable, no file access).

    Attributes
    ----------
    realisation : Realisation
    family : PerturbedSupercell or Jammed
    base : dict or None
        The base array of a ``perturbed-supercell`` family read from a file, as a
        contract document (so that remote workers need no access to the file).
    sensitivity : bool
        Compute the law's sensitivity to the normals
        (:func:`granstress.ensembles.mechanism.mechanism`).
    """

    realisation: Realisation
    family: PerturbedSupercell | Jammed
    base: dict[str, Any] | None = None
    sensitivity: bool = True


def tasks(spec: Spec, which: list[Realisation] | None = None) -> list[Task]:
    """The tasks of the given realisations (default: all of the spec)."""
    which = realisations(spec) if which is None else which
    fams = {f.name: f for f in spec.families}
    return [Task(r, fams[r.family], spec.arrays.get(r.family)) for r in which]


def find(spec: Spec, rid: str) -> Task:
    """The task of the realisation ``rid`` of the spec.

    Raises
    ------
    InputError
        Field ``ID`` when the spec has no such realisation.
    """
    for r in realisations(spec):
        if r.id == rid:
            return tasks(spec, [r])[0]
    raise InputError("ID", f"no realisation {rid!r} in this ensemble (ensemble rows lists them)")


def build(task: Task) -> PeriodicArray:
    """The array of one realisation (deterministic).

    Parameters
    ----------
    task : Task

    Returns
    -------
    PeriodicArray
    """
    r, f = task.realisation, task.family
    if isinstance(f, PerturbedSupercell):
        if task.base is not None:
            base = array_from_dict(task.base)
        else:
            base = generators.generate(f.array, **dict(f.array_params))
        return generators.disordered_supercell(
            base, r.params["supercell"], r.params["amplitude"], r.seed
        )
    jamming = importlib.import_module(JAMMING_MODULE)
    res = jamming.jam(f.dimension, r.params["grains"], r.params["pressure"], law=f.law, seed=r.seed)
    return res.to_array()


def _n_rows(N: np.ndarray) -> list[list[float]]:
    """Constitutive equations as flattened d x d rows, each with its sign fixed
    (largest-magnitude entry positive)."""
    out = []
    for n in np.asarray(N, dtype=float):
        flat = n.reshape(-1)
        k = int(np.argmax(np.abs(flat)))
        out.append((flat if flat[k] >= 0 else -flat).tolist())
    return out


def compute(task: Task) -> dict[str, Any]:
    """Build and analyse one realisation; the row of the store.

    Failures are caught: the row then has ``error`` set and no results.

    Parameters
    ----------
    task : Task

    Returns
    -------
    dict
        The columns of :data:`granstress.ensembles.store.SCHEMA`.
    """
    r = task.realisation
    row: dict[str, Any] = {
        "id": r.id,
        "family": r.family,
        "kind": r.kind,
        "index": r.index,
        "seed": r.seed,
        "params": _canonical_json(r.params),
        "error": None,
    }
    t0 = time.perf_counter()
    try:
        arr = build(task)
        t1 = time.perf_counter()
        row["build_s"] = t1 - t0
        an = analyze(arr, solver=SOLVER)
        d = arr.dimension
        ch = an.characteristics
        gaps = [dec.gap_ratio for dec in an.rank_decisions]
        finite = [g for g in gaps if np.isfinite(g)]
        t2 = time.perf_counter()
        mech = mechanism(an, sensitivity=task.sensitivity)
        row.update(mech.to_dict())
        row["mechanism_s"] = time.perf_counter() - t2
        row.update(
            dimension=d,
            grains=arr.n_grains,
            contacts=arr.n_contacts,
            unknowns=an.unknowns,
            equations=an.equations,
            rank=an.rank,
            self_stresses=an.self_stresses,
            stress_dimension=an.stress_dimension,
            local_self_stresses=an.local_self_stresses,
            **{"class": an.class_},
            N=_n_rows(an.constitutive_equations),
            differential=int(len(an.differential_equations)),
            rays=an.rays.tolist() if d == 2 else [],
            ray_angles_deg=ch.angles_deg.tolist() if ch is not None else [],
            complex_roots=ch.complex_roots if ch is not None else None,
            elliptic=bool(ch.complex_roots > 0) if ch is not None else None,
            rank_gap=min(finite) if finite else None,
            rank_clear=all(dec.clear for dec in an.rank_decisions),
        )
        row["analyze_s"] = t2 - t1
    except Exception as exc:  # noqa: BLE001 - a failed realisation is a result
        row["error"] = " ".join(f"{type(exc).__name__}: {exc}".split())[:500]
        row.setdefault("build_s", time.perf_counter() - t0)
    return row
