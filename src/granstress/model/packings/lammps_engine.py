"""The jamming protocol run in LAMMPS (``granstress jam --engine lammps``).

The same soft grains, force laws, initial state and pressure search as
:mod:`granstress.model.packings.jamming`, with LAMMPS doing the minimisation
through its Python module (the ``lammps`` wheel, extra ``granstress[lammps]``;
the wheel loads only after MPICH's library is loaded, which :func:`load_lammps`
does):

- frictionless grains, harmonic law: ``pair_style harmonic/cut`` with
  ``E = k (s - r)**2``, ``k = 1 / (2 s**2)`` for every pair of grain types;
- frictionless grains, Hertzian law: ``pair_style granular`` with the ``hertz``
  normal model, no damping and no tangential force, and the stiffness per type pair
  that gives the same ``U = (1 - r/s)**(5/2) / (5/2)``;
- the minimisations (:class:`LammpsSettings`): ``min_style cg`` for the coarse ones
  (the fewest force evaluations of the styles measured in bench/jam.py), ``min_style
  fire`` for the polish down to round-off, with the time step set from the stiffest
  contact so that FIRE's largest step (10 time steps) is the built-in engine's
  (LAMMPS's default 0.005 made FIRE take 5.5 times more steps); every minimisation
  is repeated until the largest net force, not LAMMPS's 2-norm, is within the
  tolerance of the mean contact force of the final state; ``change_box ... remap``
  for every rescaling;
- frictional grains (``friction = mu > 0``): ``pair_style granular`` with the same
  normal law (``hooke`` for harmonic, ``hertz`` for Hertzian, with the stiffness
  per type pair that gives ``f = (1/s)(1 - r/s)**(alpha-1)``), viscoelastic normal
  damping, ``tangential linear_history`` with Coulomb coefficient ``mu`` and the
  grains' rotations; damped dynamics (``fix nve/sphere`` plus ``fix viscous``)
  relax every compression until the kinetic energy has decayed.

The contacts and their forces are read back with ``compute property/local patom1
patom2`` and ``compute pair/local dist fx fy fz`` (the force on the first atom of
every pair). LAMMPS runs in-process on one core, with no log and no screen output.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import os
import sys
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from granstress.core.errors import GranstressError, InputError
from granstress.model.packings import pressuresearch as PS
from granstress.model.packings import softgrains as J
from granstress.model.packings.jamresult import JamResult, build_jam_result
from granstress.model.packings.minimisers import DT_FACTOR
from granstress.model.packings.pressuresearch import SearchBounds

#: Message of the error raised when the lammps extra is not installed.
MISSING = "the LAMMPS engine needs the lammps package: install granstress[lammps]"

#: Frictional relaxation stops when the largest net force on a backbone grain is below
#: this fraction of the mean contact force (damped dynamics converge linearly: 64 disks
#: at MU = 0.5 reached 1.3e-4, 3.8e-7 and 1.3e-9 in 20,000, 34,000 and 58,000 steps for
#: the goals 1e-3, 1e-5 and 1e-8) ...
FRICTION_FTOL = 1e-8

#: ... and the relaxations of the search before the last one stop at this.
FRICTION_COARSE_FTOL = 1e-2

#: Steps per block of damped dynamics between convergence checks, and most blocks.
FRICTION_BLOCK = 2000
FRICTION_BLOCKS = 100


#: FIRE steps allowed per minimisation: this plus this many per grain (LAMMPS's FIRE
#: creeps along the soft modes of a packing near jamming; the residual it reached
#: is reported).
MAX_FIRE_STEPS = 50_000
MAX_FIRE_STEPS_PER_GRAIN = 100


class LammpsMissing(GranstressError):
    """The ``lammps`` module (extra ``granstress[lammps]``) cannot be loaded."""


class LammpsError(GranstressError):
    """LAMMPS stopped with an error (out of memory, a failed command): one line,
    exit code 1 on the command line (a failure of the environment, not of the input)."""

    exit_code = 1


def lammps_error(exc: BaseException) -> LammpsError:
    """A LAMMPS exception (``ERROR on proc 0: Failed to allocate ...``) as one line."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    text = text.removeprefix("Exception:").strip()
    low = text.lower()
    if "allocate" in low or "memory" in low:
        return LammpsError(f"LAMMPS ran out of memory ({text})")
    return LammpsError(f"LAMMPS failed ({text})")


def load_lammps() -> Any:
    """Import the ``lammps`` module, preloading MPICH's library first.

    Returns
    -------
    module
        The ``lammps`` Python module.

    Raises
    ------
    LammpsMissing
        With the one-line :data:`MISSING` message.
    """
    for folder in (os.path.join(sys.prefix, "lib"), os.path.join(sys.base_prefix, "lib")):
        lib = os.path.join(folder, "libmpi.so.12")
        if os.path.exists(lib):
            with contextlib.suppress(OSError):
                ctypes.CDLL(lib, mode=ctypes.RTLD_GLOBAL)
            break
    try:
        import lammps
    except (ImportError, OSError):
        raise LammpsMissing(MISSING) from None
    return lammps


def _f(x: float) -> str:
    """A number as LAMMPS reads it, all digits kept."""
    return f"{float(x):.17g}"


def _types(radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Type (1-based) of every grain and the radius of every type."""
    values, inverse = np.unique(radii, return_inverse=True)
    return inverse.astype(int) + 1, values


@dataclass(frozen=True)
class LammpsSettings:
    """How the LAMMPS engine minimises (measured against each other in bench/jam.py).

    Attributes
    ----------
    coarse_style : str
        ``min_style`` of the coarse minimisations (``cg`` or ``fire``); Hertzian
        grains (``pair_style granular``, which tallies no energy for a line search)
        always use ``fire``.
    polish_style : str
        ``min_style`` of the minimisations down to round-off.
    timestep : float or None
        LAMMPS time step; None: FIRE's largest step (10 time steps) equal to the
        built-in engine's, ``DT_FACTOR / sqrt(2 (d + 1) k_max)``.
    rounds : int
        Most ``minimize`` commands per minimisation while the largest net force is
        above the tolerance.
    """

    coarse_style: str = "cg"
    polish_style: str = "fire"
    timestep: float | None = None
    rounds: int = 20


class LammpsSystem:
    """A LAMMPS instance holding the soft grains; the :class:`~jamming.PressureEngine`.

    Parameters
    ----------
    radii : ndarray, shape (N,)
    positions : ndarray, shape (N, d)
    box : float
    law : str
    dimension : int
    friction : float
        Coulomb coefficient; 0: frictionless (energy minimisation).
    """

    def __init__(
        self,
        radii: np.ndarray,
        positions: np.ndarray,
        box: float,
        law: str,
        dimension: int,
        friction: float = 0.0,
        settings: LammpsSettings | None = None,
    ) -> None:
        lammps = load_lammps()
        self.settings = settings if settings is not None else LammpsSettings()
        self.lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
        self.constants = lammps.constants
        self.radii = np.asarray(radii, dtype=float)
        self.n = len(self.radii)
        self.d = dimension
        self.law = law
        self.alpha = J.law_exponent(law)
        self.friction = float(friction)
        self.box = float(box)
        # pair granular (atom_style sphere) for friction and for the Hertzian law
        self.granular = bool(self.friction) or law == "hertz"
        self._setup(np.asarray(positions, dtype=float))

    # ------------------------------------------------------------------ set-up
    def _setup(self, x: np.ndarray) -> None:
        d, L = self.d, self.box
        types, type_radii = _types(self.radii)
        nt = len(type_radii)
        z = "-0.5 0.5" if d == 2 else f"0 {_f(L)}"
        style = "sphere" if self.granular else "atomic"
        self.lmp.commands_string(
            f"""
            units lj
            dimension {d}
            boundary p p p
            atom_style {style}
            atom_modify map array
            comm_modify vel yes
            region cell block 0 {_f(L)} 0 {_f(L)} {z}
            create_box {nt} cell
            neighbor {J.SKIN} bin
            neigh_modify delay 0 every 1 check yes
            """
        )
        xx = np.zeros((self.n, 3))
        xx[:, :d] = np.mod(x, L)
        self.lmp.create_atoms(
            self.n, list(range(1, self.n + 1)), types.tolist(), xx.ravel().tolist()
        )
        if self.granular:
            for t, rt in enumerate(type_radii, start=1):
                self.lmp.command(f"set type {t} diameter {_f(2 * rt)}")
            self.lmp.command("set group all density 1.0")
            self._granular(type_radii)
        else:
            self.lmp.command("mass * 1.0")
            self.lmp.command("pair_style harmonic/cut")
            for a, b, s in self._pairs_of_types(type_radii):
                self.lmp.command(f"pair_coeff {a} {b} {_f(1.0 / (2.0 * s * s))} {_f(s)}")
        if not self.friction:
            k_max = 1.0 / (2.0 * float(self.radii.min())) ** 2
            dt = self.settings.timestep
            if dt is None:
                dt = DT_FACTOR / math.sqrt(2.0 * (d + 1) * k_max) / 10.0
            self.lmp.command(f"timestep {_f(dt)}")
            self._style = ""
        if d == 2:
            self.lmp.command("fix twod all enforce2d")
        cut = "radius" if self.granular else "type"
        # pair granular's single() gives the normal force; its extra quantities p1-p3
        # are the tangential force on the first atom
        tangential = " p1 p2 p3" if self.friction else ""
        self.lmp.commands_string(
            f"""
            compute pid all property/local patom1 patom2 cutoff {cut}
            compute pfl all pair/local dist fx fy fz{tangential} cutoff {cut}
            compute pvir all pressure NULL virial
            compute ke all ke
            thermo_style custom step pe c_pvir c_ke fmax fnorm
            thermo 0
            """
        )

    def _pairs_of_types(self, type_radii: np.ndarray):
        nt = len(type_radii)
        for a in range(nt):
            for b in range(a, nt):
                yield a + 1, b + 1, float(type_radii[a] + type_radii[b])

    def _granular(self, type_radii: np.ndarray) -> None:
        # normal force f = (1/s) (1 - r/s)**(alpha - 1) with overlap delta = s - r:
        # hooke: f = kn delta, kn = 1/s**2; hertz: f = kn a delta with a = sqrt(R delta),
        # R the effective radius R_i R_j / (R_i + R_j): kn = s**-2.5 / sqrt(R)
        self.lmp.command("pair_style granular")
        mu = self.friction
        for a, b, s in self._pairs_of_types(type_radii):
            ra, rb = type_radii[a - 1], type_radii[b - 1]
            if self.law == "harmonic":
                kn, normal = 1.0 / s**2, "hooke"
            else:
                kn, normal = s**-2.5 / math.sqrt(ra * rb / (ra + rb)), "hertz"
            if mu:
                kt = 2.0 / 7.0 * kn
                tangential = f"{_f(kn)} 0.5 tangential linear_history {_f(kt)} 0.5 {_f(mu)}"
            else:  # frictionless and undamped (energy minimisation)
                tangential = f"{_f(kn)} 0.0 tangential linear_nohistory 0.0 0.0"
            self.lmp.command(f"pair_coeff {a} {b} {normal} {tangential}")
        if not mu:
            return
        # time step and viscous damping from the stiffest contact and lightest grain
        k_max = 1.0 / (2.0 * float(type_radii.min())) ** 2
        m_min = 4.0 / 3.0 * math.pi * float(type_radii.min()) ** 3
        dt = 0.05 * math.sqrt(m_min / k_max)
        gamma = 0.2 * math.sqrt(k_max * m_min)
        self.lmp.commands_string(
            f"""
            timestep {_f(dt)}
            fix integrate all nve/sphere{" disc" if self.d == 2 else ""}
            fix damp all viscous {_f(gamma)}
            """
        )

    # ------------------------------------------------------------------ state
    def positions(self) -> np.ndarray:
        """Centres ordered by grain index, shape (N, d), in ``[0, L)``."""
        x = self.lmp.numpy.extract_atom("x")[: self.n, : self.d].copy()
        ids = self.lmp.numpy.extract_atom("id")[: self.n].copy()
        out = np.empty_like(x)
        out[ids - 1] = x
        out = np.mod(out, self.box)
        out[out >= self.box] = 0.0
        return out

    def contacts(self) -> dict[str, np.ndarray]:
        """Contacts read from LAMMPS: ``i, j`` (0-based), ``dist``, ``force`` on i, ``dx``."""
        self.lmp.command("run 0 post no")
        C = self.constants
        ids = self.lmp.numpy.extract_compute("pid", C.LMP_STYLE_LOCAL, C.LMP_TYPE_ARRAY)
        loc = self.lmp.numpy.extract_compute("pfl", C.LMP_STYLE_LOCAL, C.LMP_TYPE_ARRAY)
        if ids is None or loc is None or len(np.atleast_2d(ids)) == 0:
            z = np.zeros(0)
            return {
                "i": z.astype(int),
                "j": z.astype(int),
                "dist": z,
                "force": np.zeros((0, self.d)),
                "dx": np.zeros((0, self.d)),
            }
        ids = np.atleast_2d(np.asarray(ids)).astype(np.int64)
        loc = np.atleast_2d(np.asarray(loc, dtype=float))
        i, j = ids[:, 0] - 1, ids[:, 1] - 1
        dist = loc[:, 0]
        fvec = loc[:, 1 : 1 + self.d].copy()  # force on atom i
        if self.friction:
            fvec += loc[:, 4 : 4 + self.d]
        x = self.positions()
        dx = x[j] - x[i]
        dx -= self.box * np.round(dx / self.box)
        s = self.radii[i] + self.radii[j]
        touching = dist < s
        if not np.allclose(np.linalg.norm(dx, axis=1), dist, rtol=1e-9, atol=1e-12):
            raise GranstressError("LAMMPS pair/local rows do not match property/local rows")
        return {
            "i": i[touching],
            "j": j[touching],
            "dist": dist[touching],
            "force": fvec[touching],
            "dx": dx[touching],
        }

    def _mean_force(self, c: dict[str, np.ndarray]) -> float:
        return float(np.mean(np.linalg.norm(c["force"], axis=1))) if len(c["dist"]) else 0.0

    def residual(self, c: dict[str, np.ndarray] | None = None) -> float:
        """Largest net force on a backbone grain over the mean contact force."""
        c = self.contacts() if c is None else c
        if len(c["dist"]) == 0:
            return 0.0
        keep = self._backbone(c)
        live = keep[c["i"]] & keep[c["j"]]
        F = np.zeros((self.n, self.d))
        np.add.at(F, c["i"][live], c["force"][live])
        np.add.at(F, c["j"][live], -c["force"][live])
        return float(np.max(np.abs(F))) / self._mean_force(c)

    def _backbone(self, c: dict[str, np.ndarray]) -> np.ndarray:
        from granstress.model.packings.spheres import rattler_threshold, remove_rattlers

        keep, _ = remove_rattlers(
            self.n, c["i"], c["j"], rattler_threshold(self.d, bool(self.friction))
        )
        return keep

    # ------------------------------------------------------------------ PressureEngine
    def minimise(self, polish: bool) -> tuple[int, float]:
        """CG or FIRE (frictionless) or damped dynamics (frictional); (steps, residual)."""
        if self.friction:
            return self._relax(polish)
        style = self.settings.polish_style if polish else self.settings.coarse_style
        if self.granular:  # pair granular tallies no energy: no line search on it
            style = "fire"
        if style != self._style:
            self.lmp.command(f"min_style {style}")
            self._style = style
        eps = np.finfo(float).eps
        k_max = 1.0 / (2.0 * float(self.radii.min())) ** 2
        floor = 10.0 * eps * self.box * k_max * math.sqrt(self.n * self.d)
        first = int(self.lmp.get_thermo("step"))
        cap = MAX_FIRE_STEPS + MAX_FIRE_STEPS_PER_GRAIN * self.n
        res = float("inf")
        for _ in range(self.settings.rounds):
            # LAMMPS's ftol bounds the 2-norm of the global force vector; that, below
            # COARSE_FTOL times the present mean contact force, bounds the largest net
            # force; each round re-reads the mean force, and the loop ends on the
            # largest-force rule of the built-in engine (the polish at round-off)
            c = self.contacts()
            fmean = self._mean_force(c)
            if fmean == 0.0:
                res = 0.0
                break
            res = self.residual(c)
            if not polish and res <= PS.COARSE_FTOL:
                break
            ftol = floor if polish else PS.COARSE_FTOL * fmean
            before = int(self.lmp.get_thermo("step"))
            self.lmp.command(f"minimize 0.0 {_f(ftol)} {cap} {2 * cap}")
            if polish:  # one minimisation to the round-off floor
                res = self.residual()
                break
            if int(self.lmp.get_thermo("step")) - before <= 1:  # nothing left to gain
                res = self.residual()
                break
        return int(self.lmp.get_thermo("step")) - first, res

    def _relax(self, polish: bool) -> tuple[int, float]:
        tol = FRICTION_FTOL if polish else FRICTION_COARSE_FTOL
        steps = 0
        res = float("inf")
        for _ in range(FRICTION_BLOCKS):
            self.lmp.command(f"run {FRICTION_BLOCK} post no")
            steps += FRICTION_BLOCK
            res = self.residual()
            if res <= tol:
                break
        return steps, res

    def measure(self) -> tuple[float, float, float]:
        c = self.contacts()
        vol = self.box**self.d
        phi = float(np.sum(J.grain_volumes(self.radii, self.d)) / vol)
        # Love-Weber: sum of r . f over the contacts (f on i, r from j to i)
        p = float(-np.sum(np.einsum("ij,ij->i", c["dx"], c["force"]))) / (self.d * vol)
        s = self.radii[c["i"]] + self.radii[c["j"]]
        m = float(np.mean(1.0 - c["dist"] / s)) if len(s) else 0.0
        return phi, p, m

    def rescale(self, factor: float) -> None:
        axes = "x y" if self.d == 2 else "x y z"
        scale = " ".join(f"{a} scale {_f(factor)}" for a in axes.split())
        self.lmp.command(f"change_box all {scale} remap")
        self.box *= factor

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.lmp.close()


def jam_lammps(
    dimension: int,
    grains: int,
    pressure: float,
    *,
    law: str = "harmonic",
    polydispersity: float = J.DEFAULT_POLYDISPERSITY,
    seed: int = 0,
    friction: float = 0.0,
    pressure_rtol: float = PS.PRESSURE_RTOL,
    max_minimisations: int | None = None,
    bounds: SearchBounds | None = None,
    progress: PS.ProgressFn | None = None,
    start: tuple[np.ndarray, float] | None = None,
    ranks: int = 1,
    settings: LammpsSettings | None = None,
) -> JamResult:
    """A jammed packing made by LAMMPS: same arguments as :func:`jamming.jam`.

    Parameters
    ----------
    friction : float
        Coulomb friction coefficient ``mu >= 0``; ``mu > 0`` makes a frictional
        DEM packing (damped dynamics with tangential history), whose backbone uses
        the rattler rule of rough grains and whose contacts carry full force vectors.
    bounds : SearchBounds, optional
        Bounds of the pressure search (``max_minimisations`` overrides its first).
    start : (positions, box), optional
        Initial state (by default :func:`jamming.initial_state` of ``seed``, the
        numpy engine's).
    ranks : int
        MPI ranks; only 1 (LAMMPS in this process) is implemented.
    settings : LammpsSettings, optional
        Minimiser styles and time step (default :class:`LammpsSettings`).

    Returns
    -------
    JamResult
        ``engine = "lammps"``.

    Raises
    ------
    LammpsMissing
        Without the lammps package.
    InputError, SingularSystemError
        As :func:`jamming.jam`.
    """
    t0 = time.perf_counter()
    J._check_inputs(dimension, grains, pressure, polydispersity, pressure_rtol)
    alpha = J.law_exponent(law)
    if not (math.isfinite(friction) and friction >= 0):
        raise InputError("friction", f"must be a non-negative number, got {friction}")
    if ranks != 1:
        raise InputError(
            "ranks", f"must be 1, got {ranks}: the engine runs LAMMPS in this process only"
        )
    if start is None:
        radii, x, L = J.initial_state(dimension, int(grains), pressure, law, polydispersity, seed)
    else:
        radii = J.bidisperse_radii(int(grains), polydispersity)
        x, L = np.array(start[0], dtype=float), float(start[1])
    if L <= 2.0 * (2.0 * radii.max() + J.SKIN):
        raise InputError(
            "grains", f"too few grains: the box ({L:.3g}) must exceed twice the cutoff"
        )
    try:
        system = LammpsSystem(radii, x, L, law, dimension, friction, settings)
    except (LammpsMissing, InputError):
        raise
    except Exception as exc:  # LAMMPS raises plain Exceptions
        raise lammps_error(exc) from None
    try:
        rtol = pressure_rtol if not friction else max(pressure_rtol, 1e-2)
        k, iterations, _ = PS.pressure_search(
            system,
            pressure,
            alpha,
            rtol,
            max_minimisations,
            progress,
            dimension,
            bounds=bounds,
        )
        return _result(system, pressure, k, iterations, law, seed, polydispersity, t0)
    except GranstressError:
        raise
    except MemoryError:
        raise LammpsError("out of memory reading the LAMMPS state back") from None
    except Exception as exc:  # LAMMPS raises plain Exceptions
        if "ERROR" in str(exc):
            raise lammps_error(exc) from None
        raise
    finally:
        system.close()


def _result(
    system: LammpsSystem,
    target: float,
    minimisations: int,
    iterations: int,
    law: str,
    seed: int,
    polydispersity: float,
    t0: float,
) -> JamResult:
    """The final state through the one result builder."""
    c = system.contacts()
    return build_jam_result(
        positions=system.positions(),
        radii=system.radii,
        box=system.box,
        i=c["i"],
        j=c["j"],
        branch=c["dx"],
        force_vectors=-c["force"],  # the force that i exerts on j
        law=law,
        friction=system.friction,
        target=target,
        iterations=iterations,
        minimisations=minimisations,
        seed=seed,
        polydispersity=polydispersity,
        seconds=time.perf_counter() - t0,
        engine="lammps",
    )
