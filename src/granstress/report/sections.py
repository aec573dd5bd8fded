"""The sections of the report that need the periodic (k = 0, first-order) analysis.

Each ``compute_*`` function fills a :class:`~granstress.report.core.Section` with
what granstress computed and the checks against the paper. The arrays come from
:mod:`granstress.generators`, the paper's closed forms from
:mod:`granstress.closedforms`, the stress ratio from :mod:`granstress.mohr`; the
engine (:mod:`granstress.analysis`) is the reference every closed form is compared
with. Sections of the finite-slab and continuum solutions are in
:mod:`granstress.report.transmission`.
"""

from __future__ import annotations

from itertools import permutations
from typing import Any

import numpy as np

from granstress.core.linalg import to_mandel
from granstress.model.array import PeriodicArray
from granstress.periodic.analysis import PeriodicAnalysis, analyze
from granstress.report import figures as F
from granstress.report.core import (
    Check,
    Section,
    Settings,
    Table,
    count_check,
    flag_check,
    require,
    subspace_distance,
)

#: Tolerance on subspace distances between a closed form and the engine.
SUBSPACE_TOL = 1e-9
#: Tolerance on relative round-off-sized residuals.
ROUNDOFF_TOL = 1e-10


def _mandel(stack: np.ndarray) -> np.ndarray:
    """Mandel rows of a stack of d x d matrices (symmetric parts)."""
    stack = np.asarray(stack, dtype=float)
    if stack.size == 0:
        return np.zeros((0, 3))
    return to_mandel(stack).reshape(len(stack), -1)


def _dist(A: np.ndarray, B: np.ndarray) -> float:
    """Subspace distance between two stacks of symmetric matrices."""
    return subspace_distance(_mandel(A), _mandel(B))


def _n_T(an: PeriodicAnalysis) -> int:
    if an.class_ in ("hyperstatic", "hypostatic"):
        return 0
    return len(an.differential_equations)


def _class_row(
    label: str, arr: PeriodicArray, an: PeriodicAnalysis, rays: str, paper: str
) -> list[Any]:
    """One row of the classes table: the engine's counts and class of ``arr``."""
    return [
        label,
        arr.dimension,
        arr.n_grains,
        an.unknowns,
        an.equations,
        arr.coordination,
        an.self_stresses,
        an.stress_dimension,
        len(an.constitutive_equations),
        _n_T(an),
        an.isotropic_residual,
        rays,
        an.class_,
        paper,
    ]


# =================================================================== counting
COUNTING_PAPER = (
    "Section 2: 'The number of unknowns per grain is z d'/2, where d' = d for grains "
    "with friction and d' = 1 for grains without, and the required force and torque "
    "give d + (d^2 - d)/2 constraints. The minimal coordination number ... is thus "
    "z_m = (d^2 + d)/d'. Without friction this gives z_m = 6, 12 in d = 2, 3 ... With "
    "friction ... z_m = 3, 4.' Frictionless spherical grains 'exhibit minimal "
    "coordination number equal to twice the dimension of space'. For M grains per cell "
    "at k = 0 'the intergranular forces will be constrained by (M - 1)d equations of "
    "force balance rather than M d ... at minimal coordination we have precisely d "
    "degrees of freedom corresponding to macroscopically uniform stress'; the anomalous "
    "honeycomb and diamond lattices (two grains related by a reflection) have "
    "(d^2 + d)/2."
)

#: (label, generator, parameters, d', spheres) of the counting table.
_COUNT_ROWS: tuple[tuple[str, str, dict[str, Any], str, bool], ...] = (
    ("triangular (2D, frictionless aspherical)", "triangular", {}, "1", False),
    ("fcc (3D, frictionless aspherical)", "fcc", {}, "1", False),
    ("honeycomb (2D, frictional)", "honeycomb", {}, "d", False),
    ("diamond (3D, frictional)", "diamond", {}, "d", False),
    ("square disks (2D, frictionless spheres)", "square_disks", {"shear": 0.3}, "1", True),
    ("sheared cubic (3D, frictionless spheres)", "cubic", {"shear": 0.3}, "1", True),
    ("disks on a triangle (2D, spheres, z > 2d)", "disks_triangular", {}, "1", True),
    ("square aspherical (2D, frictionless, z < 6)", "square_aspherical", {}, "1", False),
)


def _paper_zm(d: int, dprime: str, spheres: bool) -> float:
    """z_m of the paper: (d^2 + d)/d' for aspherical grains, 2d for frictionless spheres."""
    if spheres:
        return 2.0 * d
    dp = d if dprime == "d" else 1
    return (d * d + d) / dp


def _paper_constraints(d: int, spheres: bool) -> int:
    """Balance equations per grain: d + (d^2 - d)/2, or d for spheres."""
    return d if spheres else d + (d * d - d) // 2


def perturbed(array: PeriodicArray, rng: np.random.Generator, amplitude: float) -> PeriodicArray:
    """A copy of ``array`` with every grain and contact moved independently.

    Grain centres move by ``amplitude`` (in units of the cell length scale). Contacts
    between two spheres stay sphere contacts (point at the middle of the new branch
    vector, normal along it); other contact points move by ``amplitude`` and
    frictionless normals tilt by about ``amplitude`` radians. Applied to a supercell,
    this turns it into a genuinely disordered cell of M grains.

    Parameters
    ----------
    array : PeriodicArray
    rng : numpy.random.Generator
    amplitude : float

    Returns
    -------
    PeriodicArray
    """
    d = array.dimension
    ell = array.length_scale
    centers = array.centers + amplitude * ell * rng.uniform(-1, 1, size=array.centers.shape)
    g, h = array.between[:, 0], array.between[:, 1]
    R = array.translations
    branch = centers[h] + R - centers[g]
    sph = array.is_sphere[g] & array.is_sphere[h] & ~array.friction
    points = array.points + amplitude * ell * rng.uniform(-1, 1, size=array.points.shape)
    normals = array.normals + amplitude * rng.normal(size=array.normals.shape) / np.sqrt(d)
    points[sph] = centers[g[sph]] + 0.5 * branch[sph]
    normals[sph] = branch[sph]
    return PeriodicArray(
        array.lattice,
        array.names,
        centers,
        array.between,
        array.offsets,
        points,
        normals,
        array.friction,
        array.description + " (disordered copy)",
    )


def _supercells(d: int, quick: bool) -> list[np.ndarray]:
    if d == 2:
        mats = [np.eye(2), [[2, 0], [0, 1]], [[1, 1], [-1, 2]]]
        if not quick:
            mats += [[[2, 0], [0, 2]], [[2, 1], [-1, 2]], [[3, 0], [0, 2]]]
    else:
        mats = [np.eye(3), np.diag([2, 1, 1])]
        if not quick:
            mats += [[[1, 1, 0], [0, 1, 1], [1, 0, 2]], np.diag([2, 2, 1]), np.diag([2, 2, 2])]
    return [np.asarray(m, dtype=np.int64) for m in mats]


def compute_counting(sec: Section, st: Settings) -> None:
    """Counting table (z_m) and the M-independence of the number of supported stresses."""
    gen = require("model.generators", "GENERATORS")
    seeds = st.seeds(1, len(_COUNT_ROWS))
    rows = []
    zrows = []
    for (label, name, params, dprime, spheres), seed in zip(_COUNT_ROWS, seeds, strict=True):
        kw = dict(params)
        kw["seed"] = seed
        arr = gen.GENERATORS[name](**kw)
        an = analyze(arr)
        d = arr.dimension
        zm_paper = _paper_zm(d, dprime, spheres)
        M = arr.n_grains
        rows.append(
            [
                label,
                d,
                "d" if dprime == "d" else "1",
                M,
                an.unknowns,
                an.equations,
                an.unknowns / M,
                _paper_constraints(d, spheres),
                arr.coordination,
                arr.minimal_coordination,
                zm_paper,
                an.self_stresses,
                an.stress_dimension,
                an.class_,
            ]
        )
        zrows.append((label, arr, an, zm_paper))
        sec.add(
            Check(
                f"z_m of {label}: engine vs paper formula",
                abs(arr.minimal_coordination - zm_paper),
                1e-12,
                "engine: 2 x equations / (M <d'>); paper: (d^2+d)/d', or 2d for spheres",
            )
        )
        minimal = abs(arr.coordination - zm_paper) < 1e-12
        if minimal:
            sec.add(
                count_check(
                    f"{label} at z = z_m: unknowns = equations",
                    an.unknowns,
                    an.equations,
                    "per cell, from the engine",
                )
            )
        else:
            want = "hyperstatic" if arr.coordination > zm_paper else "hypostatic"
            sec.add(
                flag_check(
                    f"{label}: z = {arr.coordination:g} vs z_m = {zm_paper:g} gives {want}",
                    an.class_ == want,
                    f"engine class: {an.class_}",
                )
            )
    sec.tables.append(
        Table(
            "Counting per cell: the engine on generator arrays (random geometries, seeded) "
            "against the paper's formula",
            [
                "array",
                "d",
                "d'",
                "M",
                "unknowns",
                "equations",
                "unknowns/grain = z d'/2",
                "constraints/grain (paper)",
                "z",
                "z_m (engine)",
                "z_m (paper)",
                "self-stresses",
                "stress dim.",
                "class",
            ],
            rows,
            key="counting",
        )
    )
    sec.results["counting"] = [
        {
            "array": r[0],
            "d": r[1],
            "M": r[3],
            "unknowns": r[4],
            "equations": r[5],
            "z": r[8],
            "z_m_engine": r[9],
            "z_m_paper": r[10],
            "self_stresses": r[11],
            "stress_dimension": r[12],
            "class": r[13],
        }
        for r in rows
    ]
    sec.text.append(
        "Every array of the table is drawn at random (distorted lattice, tilted normals, "
        "moved contact points) by `granstress.generators` and analysed by the engine, "
        "which counts the force and torque balance equations that are not identically "
        "zero (torque rows of spheres drop out) and the contact-force unknowns. The "
        "paper's formula is evaluated from d, the friction and the grain shape alone."
    )

    # ---- M-independence
    cases: tuple[tuple[str, str, dict[str, Any], str], ...] = (
        ("triangular", "triangular", {}, "GL"),
        ("fcc", "fcc", {}, "GL"),
        ("sheared square disks", "square_disks", {"shear": 0.3}, "GL"),
        ("sheared cubic", "cubic", {"shear": 0.3}, "GL"),
        ("honeycomb, c != 0", "honeycomb", {"c": (0.06, -0.04)}, "GL"),
        ("honeycomb, c = 0", "honeycomb", {}, "DL"),
        ("diamond, c = 0", "diamond", {}, "DL"),
    )
    rng = st.rng(2)
    mrows = []
    worst_exact = 0.0
    worst_dis = 0.0
    worst_square = 0.0
    for (label, name, params, paper_class), seed in zip(
        cases, st.seeds(3, len(cases)), strict=True
    ):
        kw = dict(params)
        kw["seed"] = seed
        base = gen.GENERATORS[name](**kw)
        d = base.dimension
        D = d * (d + 1) // 2
        expected = D if paper_class == "DL" else d
        for S in _supercells(d, st.quick):
            sup = base.supercell(S)
            self_chain = bool(
                np.any(sup.is_sphere[sup.between[:, 0]] & (sup.between[:, 0] == sup.between[:, 1]))
            )
            for kind, arr in (("exact", sup), ("disordered", perturbed(sup, rng, 0.03))):
                an = analyze(arr)
                want: int | str = expected if kind == "exact" else d
                if kind == "disordered" and self_chain:
                    # a sphere touching its own periodic image carries force only along
                    # that lattice vector whatever the disorder: not a generic array
                    want = "not generic"
                elif kind == "exact":
                    worst_exact = max(worst_exact, abs(an.stress_dimension - int(want)))
                else:
                    worst_dis = max(worst_dis, abs(an.stress_dimension - int(want)))
                worst_square = max(worst_square, abs(an.unknowns - an.equations))
                mrows.append(
                    [
                        label,
                        " ".join(str(list(map(int, r))) for r in S),
                        kind,
                        arr.n_grains,
                        an.unknowns,
                        an.equations,
                        an.self_stresses,
                        an.stress_dimension,
                        want,
                        an.class_,
                    ]
                )
    # one row per array and kind of cell; every supercell's numbers are in results.json
    grouped: dict[tuple[str, str], list[list[Any]]] = {}
    for r in mrows:
        grouped.setdefault((r[0], r[2]), []).append(r)

    def _join(vals: list[Any]) -> str:
        return ", ".join(str(v) for v in vals)

    srows = [
        [
            label,
            kind,
            _join([r[3] for r in rs]),
            _join([r[6] for r in rs]),
            _join([r[7] for r in rs]),
            _join([r[8] for r in rs]),
            _join(sorted({r[9] for r in rs})),
        ]
        for (label, kind), rs in grouped.items()
    ]
    sec.tables.append(
        Table(
            "k = 0 count of macroscopic stress degrees of freedom for M grains per cell: "
            "supercells S of generator arrays (listed in the order of increasing |det S|), "
            "exact and with every grain and contact moved independently (disordered, "
            "amplitude 0.03)",
            [
                "array",
                "cell",
                "M (grains per cell)",
                "self-stresses",
                "stress dim. (engine)",
                "paper",
                "classes",
            ],
            srows,
            key="m_independence",
        )
    )
    sec.results["m_independence"] = [
        dict(
            zip(
                [
                    "array",
                    "supercell",
                    "cell",
                    "M",
                    "unknowns",
                    "equations",
                    "self_stresses",
                    "stress_dimension",
                    "paper",
                    "class",
                ],
                r,
                strict=True,
            )
        )
        for r in mrows
    ]
    sec.text.append(
        "For the second table each array is repeated on supercells S (M = |det S| times "
        "its grains) and, separately, the supercell is disordered by moving every grain "
        "and contact of the big cell independently, which removes any symmetry between "
        "the copies. The paper's count is d for a generic minimal array and (d^2+d)/2 for "
        "the centrosymmetric two-grain frictional cells; disordering them makes them "
        "generic (d). Self-stresses beyond the stress dimension are local (they carry no "
        "macroscopic stress): exact supercells fold Bloch solutions of the primitive "
        "cell onto k = 0. Disordered sphere cells in which a sphere touches its own "
        "periodic image are marked 'not generic' and not checked: such a contact can only "
        "push along the lattice vector that joins the images, so the chain of images stays "
        "straight whatever the disorder, and the engine rightly finds fewer supported "
        "stresses (class `degenerate`)."
    )
    sec.add(
        Check(
            "supported stresses of exact supercells = paper's count (d, or (d^2+d)/2 for DL)",
            worst_exact,
            0.0,
            "max over arrays and supercells of |stress dim. - paper|",
        )
    )
    sec.add(
        Check(
            "supported stresses of disordered M-grain cells = d",
            worst_dis,
            0.0,
            "max over arrays and supercells of |stress dim. - d|",
        )
    )
    sec.add(
        Check(
            "every M-grain cell stays at minimal coordination (unknowns = equations)",
            worst_square,
            0.0,
            "max |unknowns - equations|",
        )
    )


# ================================================================= triangular
TRIANGULAR_PAPER = (
    "Section 3, frictionless aspherical grains on a triangular lattice: with lattice "
    "vectors a1 + a2 + a3 = 0 and normals rescaled to m1 + m2 + m3 = 0, 'the "
    "constitutive equation restricting the stress tensor can be written explicitly as "
    "Trace(P.S) = 0' (eq. 6) with the order parameter 'P = R.m2 R.a1 - R.m1 R.a2' "
    "(eq. 7), R a rotation by pi/2. 'The order parameter P is intrinsically chiral, "
    "with its sign sensitive to how we index contacts round the grain. If the isotropic "
    "part of P happens to vanish, then our constitutive equation reduces to Fixed "
    "Principal Axes (FPA)'; 'Trace P = m2.a1 - m1.a2 = 0' (eq. 8) is a special case."
)


def _perm_sign(p: tuple[int, ...]) -> int:
    s = 1
    p = list(p)
    for i in range(len(p)):
        while p[i] != i:
            j = p[i]
            p[i], p[j] = p[j], p[i]
            s = -s
    return s


def compute_triangular(sec: Section, st: Settings) -> None:
    """Tr(P.S) = 0 against the engine, chirality of P, the FPA special case."""
    gen = require("model.generators", "triangular")
    cf = require(
        "periodic.closedforms",
        "triangular_law",
        "triangular_order_parameter",
        "triangular_geometry",
        "chirality",
    )
    n = st.n(20, 2000)
    seeds = st.seeds(10, n)
    worst_sub = 0.0
    worst_eq6 = 0.0
    worst_iso = 0.0
    worst_perm = 0.0
    worst_relabel_engine = 0.0
    worst_mirror = 0.0
    min_flip = np.inf
    classes: dict[str, int] = {}
    min_trace = np.inf
    samples = []
    mirror = np.diag([1.0, -1.0])
    for i, seed in enumerate(seeds):
        arr = gen.triangular(
            distortion=0.3, normal_tilt=0.6, point_jitter=0.1, twist=0.0, seed=seed
        )
        an = analyze(arr)
        classes[an.class_] = classes.get(an.class_, 0) + 1
        N_e = an.constitutive_equations
        N_c = cf.triangular_law(arr)
        worst_sub = max(worst_sub, _dist(N_c, N_e))
        P = cf.triangular_order_parameter(arr)
        nP = float(np.linalg.norm(P))
        # eq. 6 on the engine's supported stresses
        for sig in an.allowed_stresses:
            worst_eq6 = max(worst_eq6, abs(float(np.trace(P @ sig))) / (nP * np.linalg.norm(sig)))
        Ps = 0.5 * (P + P.T)
        iso_closed = abs(float(np.trace(P))) / (np.sqrt(2.0) * float(np.linalg.norm(Ps)))
        worst_iso = max(worst_iso, abs(an.isotropic_residual - iso_closed))
        min_trace = min(min_trace, abs(float(np.trace(P))) / nP)
        if i < 8:
            samples.append(
                [
                    seed,
                    float(np.trace(P)) / nP,
                    an.isotropic_residual,
                    iso_closed,
                    _dist(N_c, N_e),
                    cf.chirality(arr),
                    an.class_,
                ]
            )
        # chirality: relabel the three contacts
        if i < st.n(5, 200):
            for perm in permutations(range(3)):
                if perm == (0, 1, 2):
                    continue
                rel = arr.permuted([0], list(perm))
                Pp = cf.triangular_order_parameter(rel)
                sgn = _perm_sign(perm)
                worst_perm = max(worst_perm, float(np.linalg.norm(Pp - sgn * P)) / nP)
                if sgn < 0:
                    min_flip = min(min_flip, float(np.linalg.norm(Pp - P)) / nP)
                worst_relabel_engine = max(
                    worst_relabel_engine, _dist(analyze(rel).constitutive_equations, N_e)
                )
            mir = arr.transformed(rotation=mirror)
            worst_mirror = max(worst_mirror, abs(cf.chirality(mir) + cf.chirality(arr)))
    sec.results.update(
        ensemble=n,
        classes=classes,
        max_subspace_distance=worst_sub,
        max_eq6_residual=worst_eq6,
        max_isotropic_mismatch=worst_iso,
        min_relative_trace_P=min_trace,
        max_relabelling_deviation=worst_perm,
        min_odd_relabelling_change=min_flip,
        max_engine_relabelling_distance=worst_relabel_engine,
        max_mirror_chirality_sum=worst_mirror,
    )
    sec.text.append(
        f"Ensemble: {n} random triangular arrays (`generators.triangular`, distortion 0.3, "
        "normal tilt 0.6 rad, contact points jittered by 0.1, seeded). For each, the "
        "engine's constitutive equation N (the complement of the supported stresses) is "
        "compared with the closed form sym(P)/|sym(P)| of `closedforms.triangular_law`, "
        "and Tr(P.sigma) is evaluated on the engine's supported stresses. Engine classes "
        f"found: {', '.join(f'{k}: {v}' for k, v in sorted(classes.items()))}."
    )
    sec.tables.append(
        Table(
            "First arrays of the ensemble: the closed form against the engine",
            [
                "seed",
                "Tr P / |P|",
                "isotropic residual (engine)",
                "|Tr P| / (sqrt2 |sym P|)",
                "subspace distance",
                "chirality",
                "class",
            ],
            samples,
            key="triangular_samples",
        )
    )
    sec.add(
        Check(
            "eq. 6-7: span of sym(P) = engine's constitutive equation",
            worst_sub,
            SUBSPACE_TOL,
            f"max subspace distance over {n} arrays",
        )
    )
    sec.add(
        Check(
            "eq. 6: Tr(P.sigma) = 0 on every supported stress",
            worst_eq6,
            ROUNDOFF_TOL,
            "max |Tr(P.sigma)| / (|P| |sigma|) over the engine's supported stresses",
        )
    )
    sec.add(
        Check(
            "eq. 8: engine's isotropic residual = |Tr P| / (sqrt2 |sym P|)",
            worst_iso,
            ROUNDOFF_TOL,
            "max absolute difference over the ensemble",
        )
    )
    sec.add(
        Check(
            "chirality: P -> sign(permutation) P under relabelling of the contacts",
            worst_perm,
            ROUNDOFF_TOL,
            "max |P' - sgn P| / |P| over the 5 non-trivial relabellings",
        )
    )
    sec.add(
        Check(
            "chirality is a real sign flip: odd relabellings change P",
            max(0.0, 1.0 - min_flip),
            0.0,
            "1 - min |P' - P| / |P| over odd relabellings, clipped at 0 (|P'-P| = 2|P| ideally)",
        )
    )
    sec.add(
        Check(
            "the engine's law does not depend on the labelling",
            worst_relabel_engine,
            SUBSPACE_TOL,
            "max subspace distance between N of relabelled and original arrays",
        )
    )
    sec.add(
        Check(
            "label-free chirality sign(a1 x a2) Tr P / |sym P| flips under a mirror image",
            worst_mirror,
            ROUNDOFF_TOL,
            "max |chi(mirror) + chi|",
        )
    )

    # ---- the FPA special case: tune the common twist of the normals until Tr P = 0
    from scipy.optimize import brentq

    n_fpa = st.n(4, 40)
    fpa_rows = []
    worst_fpa_iso = 0.0
    worst_fpa_class = 0
    n_roots = 0
    sweep = None
    for j, seed in enumerate(st.seeds(11, n_fpa)):

        def tr(tw: float, seed: int = seed) -> float:
            a = gen.triangular(
                distortion=0.3, normal_tilt=0.6, point_jitter=0.1, twist=tw, seed=seed
            )
            P = cf.triangular_order_parameter(a)
            return float(np.trace(P) / np.linalg.norm(P))

        grid = np.linspace(-1.2, 1.2, 49)
        vals = np.array([tr(t) for t in grid])
        idx = np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0)
        if len(idx) == 0:
            fpa_rows.append([seed, None, None, None, "no root of Tr P in the twist range"])
            continue
        t0 = None
        for k in idx[np.argsort(np.abs(grid[idx]))]:
            # Tr P / |P| also changes sign where the orientation of the normal triangle
            # flips (a jump, not a root): keep only true roots
            cand = brentq(tr, grid[k], grid[k + 1], xtol=1e-15, rtol=1e-15)
            if abs(tr(cand)) < 1e-10:
                t0 = float(cand)
                break
        if t0 is None:
            fpa_rows.append([seed, None, None, None, "Tr P changes sign only by jumps here"])
            continue
        n_roots += 1
        arr0 = gen.triangular(
            distortion=0.3, normal_tilt=0.6, point_jitter=0.1, twist=t0, seed=seed
        )
        an0 = analyze(arr0)
        arr1 = gen.triangular(
            distortion=0.3, normal_tilt=0.6, point_jitter=0.1, twist=t0 + 0.05, seed=seed
        )
        an1 = analyze(arr1)
        worst_fpa_iso = max(worst_fpa_iso, an0.isotropic_residual)
        worst_fpa_class += int(an0.class_ != "FPA") + int(an1.class_ != "GL")
        fpa_rows.append(
            [seed, t0, tr(t0), an0.isotropic_residual, f"{an0.class_}; twist + 0.05: {an1.class_}"]
        )
        if j == 0:
            tws = np.linspace(t0 - 0.6, t0 + 0.6, st.n(25, 61))
            eng, clo = [], []
            for tw in tws:
                a = gen.triangular(
                    distortion=0.3, normal_tilt=0.6, point_jitter=0.1, twist=tw, seed=seed
                )
                P = cf.triangular_order_parameter(a)
                eng.append(analyze(a).isotropic_residual)
                clo.append(abs(float(np.trace(P))) / (np.sqrt(2) * np.linalg.norm(0.5 * (P + P.T))))
            sweep = (tws, np.array(eng), np.array(clo), t0, seed)
    sec.tables.append(
        Table(
            "FPA special case: the common twist of the normals tuned (root finding on the "
            "closed form) until Tr P = 0, then the engine asked",
            ["seed", "twist (rad)", "Tr P / |P|", "isotropic residual (engine)", "engine class"],
            fpa_rows,
            key="fpa_tuned",
            shown=8,
        )
    )
    sec.results["fpa_tuned"] = fpa_rows
    sec.add(
        Check(
            "Tr P = 0 (eq. 8) makes the engine support the isotropic stress (FPA)",
            worst_fpa_iso,
            1e-9,
            f"max engine isotropic residual at the tuned twist, {n_fpa} geometries",
        )
    )
    sec.add(
        count_check(
            "Tr P = 0 reached by tuning the twist (geometries with a root)",
            min(n_roots, 1),
            1,
            f"{n_roots} of {n_fpa} geometries have a root of Tr P for |twist| <= 1.2 rad",
        )
    )
    sec.add(
        Check(
            "engine class: FPA at Tr P = 0, GL once detuned",
            float(worst_fpa_class),
            0.0,
            "number of mismatches",
        )
    )
    sec.add(
        Check(
            "FPA is a special case: no random array of the ensemble has Tr P = 0",
            0.0 if min_trace > 1e-9 else 1.0,
            0.0,
            f"min |Tr P|/|P| over the ensemble = {min_trace:.3g} (> 1e-9, i.e. not zero to "
            "round-off, passes)",
        )
    )
    if sweep is not None:
        tws, eng, clo, t0, seed = sweep
        fig = F.new_figure(6.4, 4.0)
        ax = fig.add_subplot()
        ax.semilogy(
            tws,
            np.maximum(clo, 1e-17),
            "-",
            color="0.4",
            lw=2.5,
            label="closed form |Tr P| / (sqrt2 |sym P|), eq. 8",
        )
        ax.semilogy(
            tws,
            np.maximum(eng, 1e-17),
            linestyle="none",
            marker="o",
            mfc="none",
            color="0.0",
            label="engine: distance of isotropic stress to supported",
        )
        ax.axvline(t0, color="0.5", ls=":", label=f"Tr P = 0 at twist {t0:.4f} rad")
        ax.set_xlabel("common twist of the contact normals (rad)")
        ax.set_ylabel("isotropic residual (dimensionless)")
        ax.set_title(f"Triangular array (seed {seed}): FPA exactly where Tr P = 0")
        ax.legend(fontsize=8)
        sec.figures.append(
            F.make(
                "triangular-fpa",
                "Distance of the isotropic stress from the engine's supported stresses "
                "(markers) and the closed form |Tr P|/(sqrt2 |sym P|) (line) as the normals "
                "are twisted together; it vanishes only at Tr P = 0 (FPA).",
                fig,
            )
        )


# ======================================================================== fcc
FCC_PAPER = (
    "Section 4, affinely distorted fcc of frictionless aspherical grains (z = 12): "
    "S = sum_i phi_i a_i n_i over six contact pairs (eq. 9); 'making S symmetric "
    "determines three of the phi_i, so that we are left with just three degrees of "
    "freedom'. The six lattice vectors are the edges of a tetrahedron; with normals "
    "rescaled so that m.m' x m'' = 1 at each vertex, every circuit 1,2,3,4 enclosing "
    "triangles 1,2,5 and 3,4,5 gives '(a1 x a2 m3 x m4 - a3 x a4 m1 x m2) : S = 0' "
    "(eq. 10), 'six constraint equations ... of which only three are linearly "
    "independent'."
)


def compute_fcc(sec: Section, st: Settings) -> None:
    """The six circuit equations of distorted fcc, their rank, against the engine."""
    gen = require("model.generators", "fcc")
    cf = require("periodic.closedforms", "fcc_circuit_equations", "fcc_paper_equations")
    n = st.n(10, 1000)
    seeds = st.seeds(20, n)
    worst_dist = 0.0
    worst_paper = 0.0
    worst_rank = 0
    worst_identity = 0.0
    n_paper = 0
    sv_rows = []
    stress_dims: dict[int, int] = {}
    for i, seed in enumerate(seeds):
        arr = gen.fcc(distortion=0.25, normal_tilt=0.3, point_jitter=0.08, seed=seed)
        an = analyze(arr)
        stress_dims[an.stress_dimension] = stress_dims.get(an.stress_dimension, 0) + 1
        eqs = cf.fcc_circuit_equations(arr)
        Mrows = _mandel(eqs)
        sv = np.linalg.svd(Mrows, compute_uv=False)
        rank = int(np.count_nonzero(sv > 1e-8 * sv[0]))
        worst_rank = max(worst_rank, abs(rank - 3))
        dist = _dist(eqs, an.constitutive_equations)
        worst_dist = max(worst_dist, dist)
        pe = cf.fcc_paper_equations(arr)
        pdist = None
        if pe is not None:
            n_paper += 1
            pdist = _dist(pe, an.constitutive_equations)
            worst_paper = max(worst_paper, pdist)
        for sig in an.allowed_stresses:
            worst_identity = max(
                worst_identity,
                float(np.max(np.abs(np.einsum("kij,ij->k", eqs, sig)))) / np.linalg.norm(sig),
            )
        if i < 6:
            sv_rows.append([seed, *(sv / sv[0]).tolist(), rank, dist, pdist])
    sec.results.update(
        ensemble=n,
        stress_dimensions=stress_dims,
        max_subspace_distance=worst_dist,
        max_rank_deviation=worst_rank,
        paper_scaling_exists=n_paper,
        max_paper_subspace_distance=worst_paper,
        max_circuit_residual=worst_identity,
    )
    sec.text.append(
        f"Ensemble: {n} random distorted fcc arrays (`generators.fcc`, distortion 0.25, "
        "normal tilt 0.3 rad, points jittered by 0.08, seeded). The six circuit equations "
        "come from `closedforms.fcc_circuit_equations` (each circuit normalised by its "
        "own triple products, which needs no rescaling of the normals) and, where the "
        "paper's rescaling m.m' x m'' = 1 exists, literally from eq. 10 "
        f"(`closedforms.fcc_paper_equations`: it existed for {n_paper} of {n}). Engine "
        f"stress dimensions found: {stress_dims}."
    )
    sec.tables.append(
        Table(
            "First arrays: singular values of the six circuit equations (Mandel "
            "coordinates, normalised by the largest), their rank, and the distance of "
            "their span to the engine's constitutive equations",
            ["seed", "s1", "s2", "s3", "s4", "s5", "s6", "rank", "distance", "eq. 10 literal"],
            sv_rows,
            key="fcc_singular_values",
        )
    )
    sec.add(
        count_check(
            "engine: three supported stresses on every array",
            max(abs(k - 3) for k in stress_dims),
            0,
            "max |stress dim. - 3|",
        )
    )
    sec.add(
        Check(
            "rank of the six circuit equations = 3",
            float(worst_rank),
            0.0,
            "max |rank - 3| (singular values > 1e-8 of the largest)",
        )
    )
    sec.add(
        Check(
            "span of the circuit equations = engine's constitutive equations",
            worst_dist,
            SUBSPACE_TOL,
            f"max subspace distance over {n} arrays",
        )
    )
    sec.add(
        Check(
            "every circuit equation vanishes on the engine's supported stresses",
            worst_identity,
            ROUNDOFF_TOL,
            "max |C_j : sigma| / |sigma|",
        )
    )
    if n_paper:
        sec.add(
            Check(
                "eq. 10 with the paper's scaling m.m' x m'' = 1 = engine (where it exists)",
                worst_paper,
                SUBSPACE_TOL,
                f"max subspace distance over the {n_paper} arrays where the scaling exists",
            )
        )
    if n_paper < n:
        sec.notes.append(
            f"The paper's rescaling of the normals (m.m' x m'' = 1 at every vertex of the "
            f"tetrahedron) has no real solution for {n - n_paper} of the {n} random "
            "geometries: each scale factor enters two vertices, so the product of the "
            "four vertex signs must be +1. The circuit identity itself does not need the "
            "rescaling (each circuit can be normalised by its own triple products) and "
            "holds on every array."
        )


# ===================================================================== cubic
CUBIC_PAPER = (
    "Section 4: 'For frictionless spheres the simplest periodic lattice of minimal "
    "coordination number, 2d, is a cubic array, sheared over in the general case. For "
    "this arrangement it is obvious that the system can support only normal stresses "
    "along the symmetry axes. When these are at right angles this corresponds to Fixed "
    "Principle Axis behaviour, but not otherwise.'"
)


def _iso_closed(a: np.ndarray) -> float:
    """Distance of the unit isotropic stress from span{a_i a_i} (Frobenius)."""
    d = a.shape[1]
    B = _mandel(np.array([np.outer(v, v) for v in a]))
    Q, _ = np.linalg.qr(B.T)
    iso = _mandel(np.eye(d)[None])[0] / np.sqrt(d)
    return float(np.linalg.norm(iso - Q @ (Q.T @ iso)))


def compute_cubic(sec: Section, st: Settings) -> None:
    """Sheared cubic / square arrays of frictionless spheres: supported stresses, FPA."""
    gen = require("model.generators", "cubic", "square_disks")
    from granstress.model.array import ArrayBuilder

    shears = np.linspace(-1.0, 1.0, st.n(9, 41))
    curves: dict[int, tuple[list[float], list[float]]] = {2: ([], []), 3: ([], [])}
    worst_dist = 0.0
    worst_iso = 0.0
    mismatches = 0
    rows = []
    cases: list[tuple[str, PeriodicArray]] = []
    for s in shears:
        cases.append((f"square disks, shear {s:.3g}", gen.square_disks(shear=float(s))))
        cases.append((f"cubic, shear {s:.3g}", gen.cubic(shear=float(s))))
    rng = st.rng(30)
    for k, seed in enumerate(st.seeds(31, st.n(4, 100))):
        cases.append((f"cubic, random strain (seed {seed})", gen.cubic(distortion=0.3, seed=seed)))
        cases.append(
            (
                f"square disks, random strain (seed {seed})",
                gen.square_disks(distortion=0.3, seed=seed),
            )
        )
        # orthogonal but rectangular and rotated axes
        lens = rng.uniform(0.6, 1.6, size=3)
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        cases.append((f"cubic, rotated rectangular #{k}", gen.cubic(lattice=np.diag(lens) @ Q.T)))
        th = rng.uniform(0, np.pi)
        R2 = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        L = np.diag(lens[:2]) @ R2.T
        b = ArrayBuilder(L, "disks on a rotated rectangular lattice")
        b.add_grain("A", [0.0, 0.0])
        for i in range(2):
            b.add_contact("A", "A", np.eye(2, dtype=int)[i], 0.5 * L[i], L[i])
        cases.append((f"rectangular disks, rotated #{k}", b.build()))
    for label, arr in cases:
        an = analyze(arr)
        a = arr.translations
        d = arr.dimension
        axes = np.array([np.outer(v, v) for v in a])
        dist = _dist(axes, an.allowed_stresses)
        worst_dist = max(worst_dist, dist)
        iso_c = _iso_closed(a)
        worst_iso = max(worst_iso, abs(iso_c - an.isotropic_residual))
        G = a @ a.T
        ortho = bool(np.max(np.abs(G - np.diag(np.diag(G)))) <= 1e-12 * np.max(np.abs(G)))
        fpa = an.class_ == "FPA"
        mismatches += int(ortho != fpa) + int(an.class_ not in ("FPA", "GL"))
        if "shear" in label:
            curves[d][0].append(float(label.rsplit(" ", 1)[1]))
            curves[d][1].append(an.isotropic_residual)
        if "shear" not in label or abs(float(label.rsplit(" ", 1)[1])) in (0.0, 0.5, 1.0):
            rows.append(
                [
                    label,
                    d,
                    an.stress_dimension,
                    ortho,
                    an.isotropic_residual,
                    iso_c,
                    dist,
                    an.class_,
                ]
            )
    sec.tables.append(
        Table(
            "Frictionless spheres on cubic (3D) and square (2D) lattices: the engine's "
            "supported stresses against span{a_i a_i}",
            [
                "array",
                "d",
                "stress dim.",
                "orthogonal axes",
                "isotropic residual (engine)",
                "closed form",
                "distance to span{a_i a_i}",
                "class",
            ],
            rows,
            key="cubic",
            shown=16,
        )
    )
    sec.results.update(
        cases=len(cases),
        max_subspace_distance=worst_dist,
        max_isotropic_mismatch=worst_iso,
        fpa_mismatches=mismatches,
        shear_sweep={
            str(d): {"shear": c[0], "isotropic_residual": c[1]} for d, c in curves.items()
        },
    )
    sec.text.append(
        f"{len(cases)} arrays: shear sweeps of the square (2D) and simple cubic (3D) sphere "
        "lattices, random affine strains, and orthogonal rectangular lattices in random "
        "orientations. The supported stresses of the engine are compared with the "
        "normal stresses along the axes, span{a_i a_i}; the distance of the isotropic "
        "stress from that span is evaluated in closed form and compared with the engine's "
        "isotropic residual."
    )
    sec.add(
        Check(
            "supported stresses = span of the normal stresses a_i a_i along the axes",
            worst_dist,
            SUBSPACE_TOL,
            "max subspace distance",
        )
    )
    sec.add(
        Check(
            "isotropic residual: engine = closed form for span{a_i a_i}",
            worst_iso,
            ROUNDOFF_TOL,
            "max absolute difference",
        )
    )
    sec.add(
        Check(
            "FPA if and only if the axes are orthogonal (otherwise GL)",
            float(mismatches),
            0.0,
            "number of arrays where the engine's class disagrees",
        )
    )
    fig = F.new_figure(6.4, 4.0)
    ax = fig.add_subplot()
    for i, d in enumerate((2, 3)):
        s_, r_ = curves[d]
        if not s_:
            continue
        stl = F.style(i)
        ax.plot(
            s_,
            r_,
            label=f"{d}D engine ({'square disks' if d == 2 else 'cubic spheres'})",
            linestyle="none",
            marker=stl["marker"],
            color=stl["color"],
            mfc="none",
        )
        ss = np.linspace(-1, 1, 201)
        cl = []
        for s in ss:
            if d == 2:
                a = np.array([[1.0, 0.0], [s, 1.0]])
            else:
                a = np.eye(3)
                a[2, 0] = s
            cl.append(_iso_closed(a))
        ax.plot(
            ss,
            cl,
            linestyle=stl["linestyle"],
            color=stl["color"],
            label=f"{d}D closed form, span{{a_i a_i}}",
        )
    ax.set_xlabel("shear of the lattice (units of the lattice spacing)")
    ax.set_ylabel("isotropic residual (dimensionless)")
    ax.set_title("Spheres on a sheared cubic lattice: FPA only when orthogonal")
    ax.legend(fontsize=8)
    sec.figures.append(
        F.make(
            "cubic-shear",
            "Distance of the isotropic stress from the supported stresses versus shear: "
            "zero (FPA) only for orthogonal axes; markers: engine, lines: span{a_i a_i}.",
            fig,
        )
    )


# ================================================================= friction
FRICTION_PAPER = (
    "Section 5, grains with friction on honeycomb (2D) and diamond (3D) lattices, two "
    "grains per cell. With the intracell contact at the centroid of the intercell "
    "contacts (c = 0) the reflection symmetry gives '(d^2 + d)/2, corresponding to a "
    "full set of symmetric stress tensors' and 'the constitutive equation then takes "
    "differential form' (Section 2, Ref. [Ball]). 'If the intracell contact is displaced "
    "by a vector c, a simple linear rather than differential constitutive equation "
    "results': the torque difference is 'Delta G = c x S x (a1 - a2) / (a1 x a2)' "
    "(eq. 12), giving 'c x sigma x (a1 - a2) = 0' (eq. 13); for diamond 'c x sigma.(a1 x "
    "a2 + a2 x a3 + a3 x a1) = 0' (eq. 14)."
)


def _matrix_text(A: np.ndarray) -> str:
    """A small matrix as text, rows in brackets, three decimals, no negative zeros."""
    A = np.round(np.asarray(A, dtype=float), 3) + 0.0
    return "[" + ", ".join("[" + ", ".join(f"{v:g}" for v in row) + "]" for row in A) + "]"


def _random_c(rng: np.random.Generator, d: int, lo: float = 0.02, hi: float = 0.12) -> np.ndarray:
    v = rng.normal(size=d)
    return v / np.linalg.norm(v) * rng.uniform(lo, hi)


def compute_friction(sec: Section, st: Settings) -> None:
    """Honeycomb and diamond: DL at c = 0, the linear laws at c != 0, the engine's rank."""
    gen = require("model.generators", "honeycomb", "diamond", "intracell_displacement")
    cf = require("periodic.closedforms", "honeycomb_law", "diamond_law")
    n = st.n(8, 500)
    rng = st.rng(40)
    summary = []
    # ---------------------------------------------------------------- c = 0
    dl_dev = 0
    for name, d in (("honeycomb", 2), ("diamond", 3)):
        D = d * (d + 1) // 2
        nt = (d * d - d) // 2
        dims, n_T, n_N, extra = [], [], [], []
        for seed in st.seeds(41 + d, n):
            arr = getattr(gen, name)(seed=seed)
            an = analyze(arr)
            dims.append(an.stress_dimension)
            n_T.append(_n_T(an))
            n_N.append(len(an.constitutive_equations))
            extra.append(an.zero_modes - d)
            dl_dev += int(an.class_ != "DL")
        summary.append(
            [
                f"{name}, c = 0",
                n,
                f"{min(dims)}..{max(dims)}",
                D,
                f"{min(n_N)}..{max(n_N)}",
                f"{min(n_T)}..{max(n_T)}",
                nt,
                f"{min(extra)}..{max(extra)}",
                "DL",
            ]
        )
        sec.add(
            Check(
                f"{name}, c = 0: every symmetric stress supported ((d^2+d)/2 = {D})",
                float(max(abs(x - D) for x in dims)),
                0.0,
                f"max |stress dim. - {D}| over {n} random geometries",
            )
        )
        sec.add(
            Check(
                f"{name}, c = 0: N = 0 and (d^2-d)/2 = {nt} differential equations",
                float(max(max(n_N), max(abs(t - nt) for t in n_T))),
                0.0,
                "max of #N and |#T - (d^2-d)/2|",
            )
        )
    sec.add(Check("c = 0 arrays are all DL", float(dl_dev), 0.0, "number of other classes"))

    # regular honeycomb: the differential law T and its rays
    hc = gen.honeycomb()
    an = analyze(hc)
    T = an.differential_equations
    rays = an.rays
    angles = np.sort(np.degrees(np.arctan2(rays[:, 1], rays[:, 0])) % 180.0)
    lat_dirs = np.sort(
        np.degrees(
            np.arctan2(
                *np.array([hc.lattice[0], hc.lattice[1], hc.lattice[1] - hc.lattice[0]]).T[::-1]
            )
        )
        % 180.0
    )
    from granstress.report.core import match_lines

    _, ray_dev = match_lines(
        rays, np.array([[np.cos(np.radians(t)), np.sin(np.radians(t))] for t in lat_dirs])
    )
    Tm = T[0] if len(T) else np.zeros((2, 2, 2))
    scale = float(np.max(np.abs(Tm))) or 1.0
    sec.text.append(
        "Regular honeycomb (c = 0): the engine's differential law sum_b d_b (T_b : sigma) "
        "= 0 has, normalised to max |T| = 1, T_x = "
        f"{_matrix_text(Tm[0] / scale)} and T_y = {_matrix_text(Tm[1] / scale)}; with force "
        "balance its characteristic form is cubic and has three real roots, rays at "
        f"{', '.join(f'{x:.2f}' for x in angles)} degrees, the three lattice directions "
        f"({', '.join(f'{x:.2f}' for x in lat_dirs)} degrees), as the array-format contract "
        "states for its honeycomb example."
    )
    dia = analyze(gen.diamond())
    dform = dia.characteristic_form or {}
    dia_c = analyze(gen.diamond(c=(0.05, -0.03, 0.02)))
    cform = dia_c.characteristic_form or {}
    sec.text.append(
        "Regular diamond (c = 0): three differential equations; with force balance the "
        f"characteristic form det Q(k) is homogeneous of degree {dform.get('degree')} in k "
        f"(fitted with relative residual {dform.get('fit_residual', float('nan')):.1e}), "
        "the 3D characteristic cone of a DL law. At c = (0.05, -0.03, 0.02) the mixed law "
        f"(two linear, one differential equation) has a form of degree {cform.get('degree')}."
    )
    sec.results["diamond_characteristic_form"] = {"c0": dform, "c_nonzero": cform}
    sec.results["regular_honeycomb"] = {
        "T": (Tm / scale).tolist(),
        "ray_angles_deg": angles.tolist(),
        "lattice_angles_deg": lat_dirs.tolist(),
        "hyperbolic": bool(an.characteristics.hyperbolic) if an.characteristics else False,
    }
    sec.add(
        Check(
            "regular honeycomb: rays of the DL law along the three lattice directions",
            ray_dev,
            1e-6,
            "largest angle (degrees) between matched rays",
        )
    )

    # ---------------------------------------------------------------- honeycomb c != 0
    worst_hc = 0.0
    worst_dg = 0.0
    factors: list[float] = []
    hc_classes: dict[str, int] = {}
    for seed in st.seeds(50, n):
        c = _random_c(rng, 2)
        arr = gen.honeycomb(c=c, seed=seed)
        an = analyze(arr)
        hc_classes[an.class_] = hc_classes.get(an.class_, 0) + 1
        worst_hc = max(worst_hc, _dist(cf.honeycomb_law(arr), an.constitutive_equations))
        dev_dg, factor = _torque_difference_deviation(arr, rng, gen)
        worst_dg = max(worst_dg, dev_dg)
        factors.append(factor)
    summary.append(
        [
            "honeycomb, c != 0",
            n,
            "2",
            2,
            "1",
            "0",
            0,
            "0",
            ", ".join(f"{k}: {v}" for k, v in hc_classes.items()),
        ]
    )
    sec.add(
        Check(
            "honeycomb, c != 0: eq. 13 = engine's constitutive equation",
            worst_hc,
            SUBSPACE_TOL,
            f"max subspace distance over {n} geometries",
        )
    )
    sec.add(
        Check(
            "eq. 12: torque difference of the two grains = c x S x (a1-a2)/(a1 x a2) up to a "
            "constant factor",
            worst_dg,
            ROUNDOFF_TOL,
            "max |Delta G - lambda eq.12| / max |Delta G| over random symmetric S, lambda "
            f"fitted per array (lambda = {min(factors):.6g} .. {max(factors):.6g})",
        )
    )
    sec.add(
        Check(
            "honeycomb, c != 0: two supported stresses (linear law)",
            float(sum(v for k, v in hc_classes.items() if k not in ("GL", "FPA"))),
            0.0,
            "number of arrays not GL/FPA",
        )
    )

    # ---------------------------------------------------------------- diamond c != 0
    worst_di = 0.0
    worst_along_c = 0.0
    ranks: dict[int, int] = {}
    di_dims: dict[int, int] = {}
    di_T: dict[int, int] = {}
    di_classes: dict[str, int] = {}
    for seed in st.seeds(60, n):
        c = _random_c(rng, 3)
        arr = gen.diamond(c=c, seed=seed)
        an = analyze(arr)
        L = cf.diamond_law(arr)  # (3, 3, 3): component k of c x sigma s
        Lm = _mandel(L)
        sv = np.linalg.svd(Lm, compute_uv=False)
        r = int(np.count_nonzero(sv > 1e-8 * sv[0]))
        ranks[r] = ranks.get(r, 0) + 1
        cc = gen.intracell_displacement(arr)
        along = np.einsum("k,kij->ij", cc / np.linalg.norm(cc), L)
        worst_along_c = max(worst_along_c, float(np.linalg.norm(along)) / float(np.linalg.norm(L)))
        worst_di = max(worst_di, _dist(L, an.constitutive_equations))
        di_dims[an.stress_dimension] = di_dims.get(an.stress_dimension, 0) + 1
        di_T[_n_T(an)] = di_T.get(_n_T(an), 0) + 1
        di_classes[an.class_] = di_classes.get(an.class_, 0) + 1
    rank_expected = 2
    sec.add(
        Check(
            "diamond, c != 0: the component of eq. 14 along c vanishes identically",
            worst_along_c,
            ROUNDOFF_TOL,
            "max |c.(c x sigma s)| coefficient / |eq. 14|",
        )
    )
    sec.add(
        Check(
            "diamond, c != 0: rank of eq. 14 = 2",
            float(max(abs(k - rank_expected) for k in ranks)),
            0.0,
            "max |rank - 2|",
        )
    )
    sec.add(
        Check(
            "diamond, c != 0: span of eq. 14 = engine's linear constitutive equations",
            worst_di,
            SUBSPACE_TOL,
            f"max subspace distance over {n} geometries",
        )
    )
    sec.add(
        Check(
            "diamond, c != 0: engine supports 6 - rank(eq. 14) = 4 stresses",
            float(max(abs(k - (6 - rank_expected)) for k in di_dims)),
            0.0,
            "max |stress dim. - 4|",
        )
    )
    summary.append(
        [
            "diamond, c != 0",
            n,
            ", ".join(map(str, sorted(di_dims))),
            "3 (eq. 14 read as three linear equations); 6 - rank(eq. 14) = 4",
            "2",
            ", ".join(map(str, sorted(di_T))),
            0,
            "1",
            ", ".join(f"{k}: {v}" for k, v in di_classes.items()),
        ]
    )
    # intercell contacts off the midpoints: generic
    arr = gen.diamond(c=(0.05, -0.03, 0.02), contact_jitter=0.1, seed=st.seed)
    an_j = analyze(arr)
    summary.append(
        [
            "diamond, c != 0, intercell contacts jittered",
            1,
            str(an_j.stress_dimension),
            3,
            str(len(an_j.constitutive_equations)),
            str(_n_T(an_j)),
            0,
            str(an_j.zero_modes - 3),
            an_j.class_,
        ]
    )
    sec.tables.append(
        Table(
            "Frictional two-grain arrays: the engine's counts (ranges over the random "
            "geometries) against the paper",
            [
                "array",
                "geometries",
                "stress dim. (engine)",
                "paper",
                "#N (engine)",
                "#T (engine)",
                "#T (paper)",
                "extra zero modes",
                "classes (engine)",
            ],
            summary,
            key="friction",
        )
    )
    sec.text.append(
        "Eq. 12 is checked directly at the grain level: for random symmetric force moments "
        "S the intercell forces f_i = S^T r_i (r_i dual to the a_i) and the intracell force "
        "-(f_1 + f_2) balance both grains in force; the torque difference of the two "
        "grains, computed from the contact points, is a fixed multiple lambda of eq. 12 "
        f"(lambda = {np.mean(factors):.6g} for tau_B - tau_A; the paper does not fix the "
        "normalisation of Delta G)."
    )
    sec.results.update(
        ensemble=n,
        torque_difference_factor=float(np.mean(factors)),
        honeycomb_max_distance=worst_hc,
        torque_difference_deviation=worst_dg,
        diamond_max_distance=worst_di,
        diamond_rank=ranks,
        diamond_stress_dimensions=di_dims,
        diamond_differential=di_T,
        diamond_classes=di_classes,
        diamond_jittered={"class": an_j.class_, "stress_dimension": an_j.stress_dimension},
    )
    sec.text.append(
        f"Ensembles of {n} random geometries each (`generators.honeycomb` / "
        "`generators.diamond`, random lattice strain and position of grain B, seeded; "
        "for c != 0 a random displacement 0.02 <= |c| <= 0.12 of the intracell contact). "
        "The closed forms are `closedforms.honeycomb_law` (eq. 13) and "
        "`closedforms.diamond_law` (eq. 14, its three components)."
    )
    sec.notes.append(
        "Diamond at c != 0: eq. 14 reads as three linear equations, which would make the "
        "array GL like the other linear cases. Its component along c, c.(c x sigma s), "
        "vanishes identically, so it carries only two linear equations (rank 2). The "
        f"engine finds stress dimension {', '.join(map(str, sorted(di_dims)))} (four "
        "supported stresses), two linear equations spanning exactly those of eq. 14, and "
        f"{', '.join(map(str, sorted(di_T)))} further equation(s) of differential form "
        "from the first order in k: class "
        f"{', '.join(sorted(di_classes))}, an instance of the intermediate class the "
        "paper conjectures for d = 3. Only intercell contacts moved off the bond "
        f"midpoints make the diamond generic ({an_j.class_}, "
        f"{an_j.stress_dimension} supported stresses)."
    )


def _torque_difference_deviation(
    arr: PeriodicArray, rng: np.random.Generator, gen: Any
) -> tuple[float, float]:
    """Deviation of Delta G from a multiple of eq. 12 over random symmetric force moments S.

    Returns ``max |Delta G - lambda X| / max |Delta G|`` with ``X = c x S x (a1 - a2) /
    (a1 x a2)`` and the least-squares factor ``lambda``.

    For a force moment S (not necessarily symmetric) the intercell forces are
    ``f_i = S^T r_i`` in the paper's ``S = sum a_i f_i``; the intracell contact carries
    ``-(f_1 + f_2)`` so both grains are balanced in force. The torques on the two
    grains are evaluated from the contact points; their difference is compared with
    eq. 12.
    """
    intra = int(np.flatnonzero(~np.any(arr.offsets, axis=1))[0])
    others = [i for i in range(arr.n_contacts) if i != intra]
    A = int(arr.between[intra, 0])
    if any(int(arr.between[i, 0]) != A for i in others):
        arr = arr.flipped([i for i in others if int(arr.between[i, 0]) != A])
    a = arr.translations[others]  # cell of B for each intercell contact, seen from A
    c = gen.intracell_displacement(arr)
    dual = np.linalg.inv(a).T  # r_i . a_j = delta_ij
    ratios = []
    for _ in range(6):
        S = rng.normal(size=(2, 2))
        S = S + S.T  # eq. 12 is stated for a symmetric force moment
        # paper: S = sum_i a_i f_i (dyadic), so f_i = S^T r_i
        f = np.array([S.T @ r for r in dual])  # force by A on B across contact i
        forces = np.zeros((arr.n_contacts, 2))
        forces[others] = f
        forces[intra] = -f.sum(axis=0)  # both grains balanced in force
        tA = 0.0
        tB = 0.0
        for ci in range(arr.n_contacts):
            rg = arr.points[ci] - arr.centers[arr.between[ci, 0]]
            rh = arr.points[ci] - arr.translations[ci] - arr.centers[arr.between[ci, 1]]
            fc = forces[ci]
            tA += -(rg[0] * fc[1] - rg[1] * fc[0])
            tB += rh[0] * fc[1] - rh[1] * fc[0]
        Rc = np.array([-c[1], c[0]])
        v = a[0] - a[1]
        Rv = np.array([-v[1], v[0]])
        closed = float(Rc @ S @ Rv) / float(a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0])
        ratios.append((tB - tA, closed))
    dG, cl = np.array(ratios).T
    factor = float(dG @ cl / (cl @ cl))
    return float(np.max(np.abs(dG - factor * cl)) / np.max(np.abs(dG))), factor


# ================================================================ classes
CLASSES_PAPER = (
    "Discussion: 'we find a general universality class GL of mechanical constitutive "
    "equation which is simple linear in the stress components ... Two further "
    "universality classes have been found. The first is where by symmetry of the "
    "granular array there is no coupling ... to Trace sigma, equivalent to FPA ... The "
    "second class, DL, is where by internal symmetry of the granular array some of the "
    "constitutive equations become differential. All of the above behaviour is summed "
    "up by the general form N:sigma + div T:sigma + ... = 0 (eq. 15). The nul space of "
    "N acting on sigma corresponds to allowed macroscopic stress fields; when this "
    "includes pure isotropic stress we have the special class FPA. When the nul space "
    "is degenerately large, T becomes crucial and we have DL behaviour ... the "
    "existence of mixed cases in three dimensions (and higher) is conjectured.'"
)


def _class_cases(st: Settings) -> list[tuple[str, str, dict[str, Any]]]:
    """(label, generator, parameters) of the universality-class table."""
    s = st.seed
    return [
        ("triangular (regular, tilted normals)", "triangular", {}),
        ("triangular (random)", "triangular", {"seed": s}),
        ("fcc (regular, tilted normals)", "fcc", {}),
        ("fcc (random)", "fcc", {"seed": s}),
        ("cubic spheres", "cubic", {}),
        ("cubic spheres, sheared 0.4", "cubic", {"shear": 0.4}),
        ("honeycomb, c = 0", "honeycomb", {}),
        ("honeycomb, c = 0 (random)", "honeycomb", {"seed": s}),
        ("honeycomb, c = (0.08, 0.03)", "honeycomb", {"c": (0.08, 0.03)}),
        ("diamond, c = 0", "diamond", {}),
        ("diamond, c = (0.05, -0.03, 0.02)", "diamond", {"c": (0.05, -0.03, 0.02)}),
        ("disks on a triangular lattice", "disks_triangular", {}),
        ("square aspherical", "square_aspherical", {}),
        ("square disks", "square_disks", {}),
        ("square disks, sheared 0.4", "square_disks", {"shear": 0.4}),
    ]


def _paper_class(arr: PeriodicArray, kind: str | None, cf: Any) -> str:
    """The class the paper's counting and closed forms give for an array.

    From the coordination against z_m (hyper/hypostatic), then the closed form:
    no linear equation -> DL; as many independent linear equations as (d^2-d)/2 ->
    GL, or FPA when they all vanish on the isotropic stress; fewer -> mixed.
    """
    d = arr.dimension
    sph = bool(np.all(arr.is_sphere))
    zm = 2.0 * d if sph else (d * d + d) / (d if np.all(arr.friction) else 1)
    if arr.coordination > zm + 1e-12:
        return "hyperstatic"
    if arr.coordination < zm - 1e-12:
        return "hypostatic"
    if kind is None:
        return "?"
    if kind == "triangular":
        eqs = cf.triangular_law(arr)
    elif kind == "fcc":
        eqs = cf.fcc_circuit_equations(arr)
    elif kind == "cubic":
        eqs = cf.cubic_law(arr)
    elif kind == "honeycomb":
        eqs = cf.honeycomb_law(arr)
    else:
        eqs = cf.diamond_law(arr)
    M = _mandel(eqs)
    scale = float(np.max(np.abs(M))) if M.size else 0.0
    if scale < 1e-12:
        return "DL"
    sv = np.linalg.svd(M / scale, compute_uv=False)
    rank = int(np.count_nonzero(sv > 1e-8 * sv[0]))
    if rank < (d * d - d) // 2:
        return "mixed"
    iso = _mandel(np.eye(d)[None])[0]
    on_iso = float(np.max(np.abs(M @ iso))) / (scale * np.sqrt(d))
    return "FPA" if on_iso < 1e-9 else "GL"


def compute_classes(sec: Section, st: Settings) -> None:
    """Every built-in array: class, counts, #N, #T, rays; the general form eq. 15."""
    gen = require("model.generators", "GENERATORS")
    cf = require("periodic.closedforms", "detect_kind")
    rows = []
    polar: list[tuple[str, np.ndarray]] = []
    mism = 0
    form_dev = 0
    gl_T = 0
    dl_N = 0
    mixed_bad = 0
    fpa_bad = 0.0
    seen = set()
    for label, name, params in _class_cases(st):
        seen.add(name)
        arr = gen.GENERATORS[name](**params)
        an = analyze(arr)
        d = arr.dimension
        kind = cf.detect_kind(arr)
        paper = _paper_class(arr, kind, cf)
        cls = an.class_
        nN = len(an.constitutive_equations)
        nT = _n_T(an)
        minimal = an.unknowns == an.equations
        if minimal and an.local_self_stresses == 0:
            form_dev = max(form_dev, abs(nN + nT - (d * d - d) // 2))
        if cls in ("GL", "FPA"):
            gl_T = max(gl_T, nT)
        if cls == "DL":
            dl_N = max(dl_N, nN)
        if cls == "mixed":
            mixed_bad += int(nN == 0 or nT == 0)
        if cls == "FPA":
            fpa_bad = max(fpa_bad, an.isotropic_residual)
        mism += int(paper != cls)
        angles = None
        if d == 2 and cls not in ("hyperstatic", "hypostatic"):
            ch = an.characteristics
            angles = ch.angles_deg if ch is not None else np.zeros(0)
            polar.append((label, angles))
        rays = "-" if angles is None else (", ".join(f"{x:.1f}" for x in angles) or "none")
        rows.append(_class_row(label, arr, an, rays, paper))
    missing = sorted(set(gen.GENERATORS) - seen)
    for name in missing:  # any generator added later still appears in the table
        arr = gen.GENERATORS[name]()
        an = analyze(arr)
        rows.append(_class_row(name, arr, an, "-", "?"))
        mism += 1
    sec.tables.append(
        Table(
            "Every built-in array (`generators.GENERATORS`, default or stated parameters): "
            "the engine's counts and class, against the class the paper's counting and "
            "closed forms give",
            [
                "array",
                "d",
                "M",
                "unknowns",
                "equations",
                "z",
                "self-stresses",
                "stress dim.",
                "#N",
                "#T",
                "isotropic residual",
                "rays (deg)",
                "class (engine)",
                "class (paper)",
            ],
            rows,
            key="classes",
        )
    )
    sec.results["classes"] = [
        dict(
            zip(
                [
                    "array",
                    "d",
                    "M",
                    "unknowns",
                    "equations",
                    "z",
                    "self_stresses",
                    "stress_dimension",
                    "n_N",
                    "n_T",
                    "isotropic_residual",
                    "rays_deg",
                    "class",
                    "paper_class",
                ],
                r,
                strict=True,
            )
        )
        for r in rows
    ]
    sec.text.append(
        "The engine computes N as the complement of the supported stresses at k = 0 and "
        "T from the first order in k of the Bloch equilibrium equations restricted to "
        "the extra zero modes (zero modes beyond rigid translations). The 'paper' column "
        "is derived independently: coordination against z_m gives hyper/hypostatic; "
        "otherwise the closed form of `granstress.closedforms` for that kind of array "
        "gives the number of independent linear equations (none: DL; fewer than "
        "(d^2-d)/2: mixed) and whether they vanish on the isotropic stress (FPA)."
    )
    sec.add(
        Check(
            "engine class = class from the paper's counting and closed forms",
            float(mism),
            0.0,
            "number of arrays that disagree",
        )
    )
    sec.add(
        Check(
            "general form: #N + #T = (d^2-d)/2 at minimal coordination",
            float(form_dev),
            0.0,
            "max |#N + #T - (d^2-d)/2|",
        )
    )
    sec.add(Check("GL and FPA laws are purely linear (T = 0)", float(gl_T), 0.0, "max #T"))
    sec.add(Check("DL laws are purely differential (N = 0)", float(dl_N), 0.0, "max #N"))
    sec.add(
        Check(
            "mixed laws have both linear and differential equations",
            float(mixed_bad),
            0.0,
            "number of mixed arrays lacking one kind",
        )
    )
    sec.add(
        Check(
            "FPA: the isotropic stress lies in the null space of N",
            fpa_bad,
            1e-9,
            "max isotropic residual over FPA arrays",
        )
    )
    if polar:
        fig = F.polar_rays(polar, "Characteristic (ray) directions of the 2D arrays")
        sec.figures.append(
            F.make(
                "ray-directions",
                "Ray directions of the 2D built-in arrays (characteristics of force balance "
                "plus the engine's law, leading order in k; lines through the origin, "
                "angles from the x axis). Elliptic arrays have none.",
                fig,
            )
        )


# ================================================================== mohr
MOHR_PAPER = (
    "Discussion: if the current stress itself sets the contact geometry, 'in two "
    "dimensions we then require to make one scalar equation out of the stress tensor "
    "alone, and assuming it to be independent of the magnitude of the stress this must "
    "reduce to a condition on the ratio of the principal stress components, "
    "sigma1/sigma2 = constant. This is of precisely the same form as classical "
    "considerations of limiting internal friction: mu = sigma_shear/sigma_normal = "
    "(sigma1 - sigma2)/(2 sqrt(sigma1 sigma2))' (eq. 16). 'In three dimensions we "
    "require three equations, which cannot be imposed on the only two principle stress "
    "ratios available.'"
)


def _max_obliquity(sigma: np.ndarray) -> tuple[float, float]:
    """Largest |tau|/|sigma_n| over the planes of a 2D compressive stress, by search.

    Returns the ratio and the plane-normal angle (radians) where it is reached.
    """
    from scipy.optimize import minimize_scalar

    def neg(theta: float) -> float:
        n = np.array([np.cos(theta), np.sin(theta)])
        t = sigma @ n
        sn = float(n @ t)
        tau = float(np.array([-n[1], n[0]]) @ t)
        return -abs(tau) / abs(sn)

    grid = np.linspace(0, np.pi, 721)
    vals = np.array([neg(t) for t in grid])
    k = int(np.argmin(vals))
    res = minimize_scalar(
        neg,
        bounds=(grid[max(k - 1, 0)], grid[min(k + 1, 720)]),
        method="bounded",
        options={"xatol": 1e-13},
    )
    return -float(res.fun), float(res.x)


def compute_mohr(sec: Section, st: Settings) -> None:
    """mu of eq. 16 against the Mohr-Coulomb angle (mohr.py) and a direct search."""
    mohr = require(
        "periodic.mohr", "mu_from_ratio", "angle_from_ratio", "mu_from_stress", "law_friction"
    )
    gen = require("model.generators", "GENERATORS")
    rng = st.rng(70)
    ratios = [1.0, 1.25, 1.5, 2.0, 3.0, 4.0, 6.0, 10.0, 20.0]
    rows = []
    dev_identity = 0.0
    dev_module = 0.0
    dev_search = 0.0
    dev_tensor = 0.0
    for r in ratios:
        s1, s2 = r, 1.0
        mu16 = (s1 - s2) / (2.0 * np.sqrt(s1 * s2))
        phi = float(mohr.angle_from_ratio(r))
        tanphi = float(np.tan(phi))
        th = rng.uniform(0, np.pi)
        Q = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        sigma = -Q @ np.diag([s1, s2]) @ Q.T  # compressive, tensile-positive convention
        obl, _ = _max_obliquity(sigma)
        mu_mod = float(mohr.mu_from_ratio(r))
        mu_t = float(mohr.mu_from_stress(sigma))
        dev_identity = max(dev_identity, abs(mu16 - tanphi) / max(1.0, mu16))
        dev_module = max(dev_module, abs(mu_mod - mu16) / max(1.0, mu16))
        dev_search = max(dev_search, abs(obl - tanphi) / max(1.0, tanphi))
        dev_tensor = max(dev_tensor, abs(mu_t - mu16) / max(1.0, mu16))
        rows.append([r, mu16, mu_mod, np.degrees(phi), tanphi, obl, mu_t])
    sec.tables.append(
        Table(
            "Principal stress ratio, the paper's mu (eq. 16) and the Mohr-Coulomb angle",
            [
                "s1/s2",
                "mu, eq. 16",
                "mohr.mu_from_ratio",
                "phi (deg), sin phi = (s1-s2)/(s1+s2)",
                "tan phi",
                "max |tau|/|sigma_n| (search over planes)",
                "mohr.mu_from_stress (rotated tensor)",
            ],
            rows,
            key="mohr",
        )
    )
    sec.add(
        Check(
            "eq. 16 = tan of the Mohr-Coulomb angle",
            dev_identity,
            1e-12,
            "max |mu - tan phi| / max(1, mu)",
        )
    )
    sec.add(Check("mohr.py's mu = eq. 16 as printed", dev_module, 1e-12, "max relative difference"))
    sec.add(
        Check(
            "eq. 16 = the largest shear-to-normal ratio over all planes",
            dev_search,
            1e-9,
            "max relative difference to a numerical search over plane angles",
        )
    )
    sec.add(
        Check(
            "mu from a rotated stress tensor = eq. 16 of its principal values",
            dev_tensor,
            1e-12,
            "max relative difference",
        )
    )

    # the 2D linear laws of the built-in arrays: the friction they mobilise
    lrows = []
    ray_dev = 0.0
    sup_dev = 0.0
    mu_dev = 0.0
    n_laws = 0
    for label, name, params in (
        ("triangular (regular)", "triangular", {}),
        ("triangular (random)", "triangular", {"seed": st.seed}),
        ("honeycomb, c = (0.08, 0.03)", "honeycomb", {"c": (0.08, 0.03)}),
        ("square disks, sheared 0.4", "square_disks", {"shear": 0.4}),
        ("square disks", "square_disks", {}),
    ):
        arr = gen.GENERATORS[name](**params)
        an = analyze(arr)
        if an.class_ not in ("GL", "FPA"):
            continue
        N = an.constitutive_equations[0]
        lf = mohr.law_friction(N)
        if lf.elliptic:
            lrows.append([label, an.class_, None, None, None, "elliptic: no rays", None])
            continue
        n_laws += 1
        e = np.asarray(lf.major_axis, dtype=float)
        ep = np.array([-e[1], e[0]])
        # the minimal state: principal axes along e (major) and e'
        if lf.fpa:
            ratio = 1.0
        else:
            ratio = float(lf.ratio_min)
        sig = -(ratio * np.outer(e, e) + np.outer(ep, ep))
        P = an.allowed_stresses.reshape(an.stress_dimension, -1)
        v = sig.reshape(-1) / np.linalg.norm(sig)
        sup_dev = max(sup_dev, float(np.linalg.norm(v - P.T @ (P @ v))))
        mu_dev = max(mu_dev, abs(float(mohr.mu_from_stress(sig)) - float(lf.mu_min)))
        half = float(lf.ray_half_angle)
        pred = np.array([np.cos(half) * e + s * np.sin(half) * ep for s in (1.0, -1.0)])
        from granstress.report.core import match_lines

        _, dev = match_lines(an.rays, pred)
        if not lf.fpa:
            ray_dev = max(ray_dev, dev)
        lrows.append(
            [
                label,
                an.class_,
                np.degrees(lf.phi_min),
                lf.mu_min,
                lf.ratio_min,
                ", ".join(f"{x:.2f}" for x in an.characteristics.angles_deg),
                dev,
            ]
        )
    sec.tables.append(
        Table(
            "The 2D linear laws of built-in arrays: smallest mobilised Mohr-Coulomb angle "
            "(principal axes along the eigenvectors of N) and the angle between the "
            "engine's rays and the slip lines at +-(45 - phi/2) degrees from the major axis",
            [
                "array",
                "class",
                "phi_min (deg)",
                "mu_min",
                "s1/s2",
                "engine rays (deg)",
                "ray vs slip line (deg)",
            ],
            lrows,
            key="law_friction",
        )
    )
    sec.text.append(
        "The first table evaluates eq. 16 as printed and the Mohr-Coulomb construction of "
        "`granstress.mohr` (the line through the origin tangent to the Mohr circle, sin "
        "phi = (s1-s2)/(s1+s2)) for a range of principal ratios, and searches numerically "
        "over all plane orientations of a randomly rotated compressive stress for the "
        "largest shear-to-normal traction ratio. The second applies the construction to "
        "the linear laws of the built-in 2D arrays: a law N:sigma = 0 fixes the ratio "
        "once the principal axes are fixed; along the eigenvectors of N it is smallest, "
        "and the engine's characteristic rays then coincide with the Mohr-Coulomb slip "
        "lines of that state (FPA laws mobilise no friction at the isotropic state)."
    )
    if n_laws:
        sec.add(
            Check(
                "the minimal state of each law is supported by the engine",
                sup_dev,
                1e-9,
                "max distance of the state from the supported stresses",
            )
        )
        sec.add(
            Check(
                "its mu (eq. 16) = tan(phi_min) of mohr.law_friction",
                mu_dev,
                1e-10,
                "max absolute difference",
            )
        )
        sec.add(
            Check(
                "engine rays = Mohr-Coulomb slip lines of the minimal state",
                ray_dev,
                1e-6,
                "max angle (degrees), GL laws",
            )
        )
    sec.results.update(
        ratios=ratios,
        max_identity_deviation=dev_identity,
        max_search_deviation=dev_search,
        law_rows=lrows,
    )
    # figure: mu versus ratio, and one Mohr circle
    fig = F.new_figure(9.6, 4.0)
    ax = fig.add_subplot(1, 2, 1)
    rr = np.linspace(1.0, 20.0, 400)
    ax.plot(rr, (rr - 1) / (2 * np.sqrt(rr)), "-", color="0.2", label="eq. 16")
    ax.plot(
        ratios,
        [r[4] for r in rows],
        linestyle="none",
        marker="o",
        mfc="none",
        color="0.0",
        label="tan phi, Mohr-Coulomb (mohr.py)",
    )
    ax.plot(
        ratios,
        [r[5] for r in rows],
        linestyle="none",
        marker="x",
        color="0.45",
        label="max |tau|/|sigma_n| (search)",
    )
    ax.set_xlabel("principal stress ratio s1/s2 (dimensionless)")
    ax.set_ylabel("friction coefficient mu (dimensionless)")
    ax.legend(fontsize=8)
    ax.set_title("mu of eq. 16 is tan of the Mohr-Coulomb angle")
    ax2 = fig.add_subplot(1, 2, 2)
    r0 = 3.0
    cen, rad = (r0 + 1) / 2, (r0 - 1) / 2
    t = np.linspace(0, np.pi, 200)
    ax2.plot(cen + rad * np.cos(t), rad * np.sin(t), "-", color="0.0", label="Mohr circle")
    phi0 = float(mohr.angle_from_ratio(r0))
    xs = np.linspace(0, r0 + 0.3, 10)
    ax2.plot(
        xs, np.tan(phi0) * xs, "--", color="0.4", label=f"tangent, phi = {np.degrees(phi0):.2f} deg"
    )
    xt = cen * np.cos(phi0) ** 2
    ax2.plot(
        [xt],
        [np.tan(phi0) * xt],
        marker="s",
        color="0.2",
        linestyle="none",
        label="plane of limiting friction",
    )
    ax2.set_xlabel("normal stress |sigma_n| (units of s2)")
    ax2.set_ylabel("shear stress |tau| (units of s2)")
    ax2.set_aspect("equal")
    ax2.set_xlim(0, r0 + 0.3)
    ax2.set_ylim(0, rad * 2.0)
    ax2.legend(fontsize=8, loc="upper left")
    ax2.set_title("s1/s2 = 3")
    sec.figures.append(
        F.make(
            "mohr",
            "Left: the paper's mu (eq. 16) against tan phi of the Mohr-Coulomb angle and a "
            "direct search over planes. Right: the Mohr circle of s1/s2 = 3 and the "
            "tangent from the origin.",
            fig,
        )
    )
