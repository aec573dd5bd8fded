"""3D distorted fcc of frictionless aspherical grains: the six circuit equations (eq. 10).

The science is :func:`ensemble` (the circuit equations of ``closedforms`` against
the engine over random arrays), :func:`checks` makes the checks, the formatting
functions the table and the note, and :func:`compute` fills the section.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granstress.model import generators
from granstress.periodic import closedforms
from granstress.periodic.analysis import analyze
from granstress.report.core import Check, Section, Settings, Table, count_check
from granstress.report.sections.common import ROUNDOFF_TOL, SUBSPACE_TOL, dist, mandel, tally

PAPER = (
    "Section 4, affinely distorted fcc of frictionless aspherical grains (z = 12): "
    "S = sum_i phi_i a_i n_i over six contact pairs (eq. 9); 'making S symmetric "
    "determines three of the phi_i, so that we are left with just three degrees of "
    "freedom'. The six lattice vectors are the edges of a tetrahedron; with normals "
    "rescaled so that m.m' x m'' = 1 at each vertex, every circuit 1,2,3,4 enclosing "
    "triangles 1,2,5 and 3,4,5 gives '(a1 x a2 m3 x m4 - a3 x a4 m1 x m2) : S = 0' "
    "(eq. 10), 'six constraint equations ... of which only three are linearly "
    "independent'."
)

#: Arrays of the ensemble shown in the singular-value table.
N_SAMPLES = 6


# ------------------------------------------------------------------ science
@dataclass(frozen=True)
class CircuitComparison:
    """The six circuit equations of one array against the engine.

    Attributes
    ----------
    seed : int
    singular_values : ndarray, shape (6,)
        Of the equations in Mandel coordinates, normalised by the largest.
    rank : int
        Singular values above 1e-8 of the largest.
    distance : float
        Subspace distance of their span to the engine's constitutive equations.
    paper_distance : float or None
        The same for eq. 10 with the paper's rescaling, where that exists.
    circuit_residual : float
        max |C_j : sigma| / |sigma| over the engine's supported stresses.
    stress_dimension : int
        Engine.
    """

    seed: int
    singular_values: np.ndarray
    rank: int
    distance: float
    paper_distance: float | None
    circuit_residual: float
    stress_dimension: int


def compare(seed: int) -> CircuitComparison:
    """Circuit equations of the random distorted fcc array ``seed`` against the engine."""
    arr = generators.fcc(distortion=0.25, normal_tilt=0.3, point_jitter=0.08, seed=seed)
    an = analyze(arr)
    eqs = closedforms.fcc_circuit_equations(arr)
    sv = np.linalg.svd(mandel(eqs), compute_uv=False)
    pe = closedforms.fcc_paper_equations(arr)
    residual = 0.0
    for sig in an.allowed_stresses:
        residual = max(
            residual,
            float(np.max(np.abs(np.einsum("kij,ij->k", eqs, sig)))) / np.linalg.norm(sig),
        )
    return CircuitComparison(
        seed=seed,
        singular_values=sv / sv[0],
        rank=int(np.count_nonzero(sv > 1e-8 * sv[0])),
        distance=dist(eqs, an.constitutive_equations),
        paper_distance=None if pe is None else dist(pe, an.constitutive_equations),
        circuit_residual=residual,
        stress_dimension=an.stress_dimension,
    )


@dataclass
class FccEnsemble:
    """The circuit equations over an ensemble of random distorted fcc arrays.

    Attributes
    ----------
    n : int
        Arrays.
    comparisons : list of CircuitComparison
    stress_dimensions : dict of int to int
        Engine stress dimensions found.
    """

    n: int
    comparisons: list[CircuitComparison] = field(default_factory=list)
    stress_dimensions: dict[int, int] = field(default_factory=dict)

    @property
    def worst_rank(self) -> int:
        """max |rank - 3|."""
        return max((abs(c.rank - 3) for c in self.comparisons), default=0)

    @property
    def worst_distance(self) -> float:
        """max subspace distance to the engine."""
        return max((c.distance for c in self.comparisons), default=0.0)

    @property
    def n_paper(self) -> int:
        """Arrays where the paper's rescaling exists."""
        return sum(c.paper_distance is not None for c in self.comparisons)

    @property
    def worst_paper(self) -> float:
        """max subspace distance of eq. 10 (literal) to the engine."""
        return max(
            (c.paper_distance for c in self.comparisons if c.paper_distance is not None),
            default=0.0,
        )

    @property
    def worst_residual(self) -> float:
        """max |C_j : sigma| / |sigma|."""
        return max((c.circuit_residual for c in self.comparisons), default=0.0)


def ensemble(st: Settings) -> FccEnsemble:
    """Compare the circuit equations with the engine on random distorted fcc arrays.

    Parameters
    ----------
    st : Settings

    Returns
    -------
    FccEnsemble
    """
    n = st.n(10, 1000)
    out = FccEnsemble(n)
    for seed in st.seeds(20, n):
        c = compare(seed)
        tally(out.stress_dimensions, c.stress_dimension)
        out.comparisons.append(c)
    return out


# ------------------------------------------------------------------- checks
def checks(e: FccEnsemble) -> list[Check]:
    """Three supported stresses, rank 3, span = engine, the circuit identity, eq. 10."""
    out = [
        count_check(
            "engine: three supported stresses on every array",
            max(abs(k - 3) for k in e.stress_dimensions),
            0,
            "max |stress dim. - 3|",
        ),
        Check(
            "rank of the six circuit equations = 3",
            float(e.worst_rank),
            0.0,
            "max |rank - 3| (singular values > 1e-8 of the largest)",
        ),
        Check(
            "span of the circuit equations = engine's constitutive equations",
            e.worst_distance,
            SUBSPACE_TOL,
            f"max subspace distance over {e.n} arrays",
        ),
        Check(
            "every circuit equation vanishes on the engine's supported stresses",
            e.worst_residual,
            ROUNDOFF_TOL,
            "max |C_j : sigma| / |sigma|",
        ),
    ]
    if e.n_paper:
        out.append(
            Check(
                "eq. 10 with the paper's scaling m.m' x m'' = 1 = engine (where it exists)",
                e.worst_paper,
                SUBSPACE_TOL,
                f"max subspace distance over the {e.n_paper} arrays where the scaling exists",
            )
        )
    return out


# --------------------------------------------------------------- formatting
def results(e: FccEnsemble) -> dict[str, Any]:
    """The ensemble's numbers for ``results.json``."""
    return dict(
        ensemble=e.n,
        stress_dimensions=e.stress_dimensions,
        max_subspace_distance=e.worst_distance,
        max_rank_deviation=e.worst_rank,
        paper_scaling_exists=e.n_paper,
        max_paper_subspace_distance=e.worst_paper,
        max_circuit_residual=e.worst_residual,
    )


def text(e: FccEnsemble) -> str:
    """What the ensemble is and where the equations come from."""
    return (
        f"Ensemble: {e.n} random distorted fcc arrays (`generators.fcc`, distortion 0.25, "
        "normal tilt 0.3 rad, points jittered by 0.08, seeded). The six circuit equations "
        "come from `closedforms.fcc_circuit_equations` (each circuit normalised by its "
        "own triple products, which needs no rescaling of the normals) and, where the "
        "paper's rescaling m.m' x m'' = 1 exists, literally from eq. 10 "
        f"(`closedforms.fcc_paper_equations`: it existed for {e.n_paper} of {e.n}). Engine "
        f"stress dimensions found: {e.stress_dimensions}."
    )


def singular_value_table(e: FccEnsemble) -> Table:
    """Singular values, rank and distances of the first arrays."""
    return Table(
        "First arrays: singular values of the six circuit equations (Mandel "
        "coordinates, normalised by the largest), their rank, and the distance of "
        "their span to the engine's constitutive equations",
        ["seed", "s1", "s2", "s3", "s4", "s5", "s6", "rank", "distance", "eq. 10 literal"],
        [
            [c.seed, *c.singular_values.tolist(), c.rank, c.distance, c.paper_distance]
            for c in e.comparisons[:N_SAMPLES]
        ],
        key="fcc_singular_values",
    )


def scaling_note(e: FccEnsemble) -> str | None:
    """Why eq. 10 cannot be written literally for some arrays (None when it always can)."""
    if e.n_paper >= e.n:
        return None
    return (
        f"The paper's rescaling of the normals (m.m' x m'' = 1 at every vertex of the "
        f"tetrahedron) has no real solution for {e.n - e.n_paper} of the {e.n} random "
        "geometries: each scale factor enters two vertices, so the product of the "
        "four vertex signs must be +1. The circuit identity itself does not need the "
        "rescaling (each circuit can be normalised by its own triple products) and "
        "holds on every array."
    )


def compute(sec: Section, st: Settings) -> None:
    """The six circuit equations of distorted fcc, their rank, against the engine."""
    e = ensemble(st)
    sec.results.update(results(e))
    sec.text.append(text(e))
    sec.tables.append(singular_value_table(e))
    sec.checks += checks(e)
    note = scaling_note(e)
    if note is not None:
        sec.notes.append(note)
