"""The Bloch equilibrium matrix E(k) of a periodic array and its k-derivative.

Rows are the balance equations of the grains of cell 0: for every grain its d force
components (rows ``g*d + a``), then for every non-spherical grain its torque
components (2D: the z component; 3D: x, y, z), after all force rows. Columns are
the contact unknowns (see :attr:`PeriodicArray.column_offsets`).

``E(k) @ x + F = 0`` is the balance of grain-level forces ``x`` under external
loads ``F``; the contact copy in the cell at ``R`` carries ``x * exp(i k.R)``.
Torque rows are divided by :attr:`PeriodicArray.length_scale` so that every entry
is dimensionless; this row scaling leaves the right null space unchanged and makes
rank decisions independent of the unit of length.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from granstress.model.array import PeriodicArray

#: Cells with at most this many unknowns use dense matrices by default.
DENSE_LIMIT = 400


@dataclass(frozen=True)
class CellPattern:
    """COO pieces of E for one cell: the entries of every contact column on its
    first grain g (``rows_g``, ``vals_g``) and on its second grain h (``rows_h``,
    ``vals_h``, which carry the Bloch phase of the contact ``contact_of_entry``).

    Finite systems (slabs) are assembled by replicating this pattern with index
    arithmetic over the cells.
    """

    rows_g: np.ndarray
    rows_h: np.ndarray
    cols: np.ndarray
    vals_g: np.ndarray
    vals_h: np.ndarray
    contact_of_entry: np.ndarray  # contact index of each h entry


class EquilibriumOperator:
    """Builds E(k) and dE/dk for one :class:`PeriodicArray` (vectorised, no grain loop).

    Parameters
    ----------
    array : PeriodicArray
        The periodic array.
    """

    def __init__(self, array: PeriodicArray) -> None:
        self.array = array

    @property
    def shape(self) -> tuple[int, int]:
        """(equations, unknowns) per cell."""
        return (self.array.n_equations, self.array.n_unknowns)

    @cached_property
    def torque_row_start(self) -> np.ndarray:
        """First torque row of every grain (-1 for spheres)."""
        a = self.array
        d = a.dimension
        nt = a.torque_rows_per_grain
        start = np.full(a.n_grains, -1, dtype=np.int64)
        ns = np.flatnonzero(~a.is_sphere)
        start[ns] = a.n_grains * d + nt * np.arange(len(ns))
        return start

    @property
    def cell_pattern(self) -> CellPattern:
        """The COO pattern of one cell (see :class:`CellPattern`)."""
        return self._blocks

    @cached_property
    def _blocks(self) -> CellPattern:
        a = self.array
        d = a.dimension
        C = a.n_contacts
        g, h = a.between[:, 0], a.between[:, 1]
        ell = a.length_scale
        # Basis B_c (d x d'_c) of the contact force: f = B_c x_c.
        # Build per-column force directions: list of (contact, column, direction vector)
        dp = a.unknowns_per_contact
        col_contact = np.repeat(np.arange(C), dp)
        ncols = len(col_contact)
        cols = np.arange(ncols)
        local = cols - a.column_offsets[col_contact]
        dirs = np.where(
            a.friction[col_contact][:, None],
            np.eye(d)[local % d],
            a.normals[col_contact],
        )  # (ncols, d): the force per unit unknown
        rows_g, rows_h, cc, vg, vh, ce = [], [], [], [], [], []
        # force rows
        for comp in range(d):
            rows_g.append(g[col_contact] * d + comp)
            rows_h.append(h[col_contact] * d + comp)
            cc.append(cols)
            vg.append(-dirs[:, comp])
            vh.append(dirs[:, comp])
            ce.append(col_contact)
        # torque rows
        ts = self.torque_row_start
        rg = a.arms_g[col_contact] / ell
        rh = a.arms_h[col_contact] / ell
        if d == 2:
            tg = -(rg[:, 0] * dirs[:, 1] - rg[:, 1] * dirs[:, 0])[:, None]
            th = (rh[:, 0] * dirs[:, 1] - rh[:, 1] * dirs[:, 0])[:, None]
        else:
            tg = -np.cross(rg, dirs)
            th = np.cross(rh, dirs)
        for comp in range(tg.shape[1]):
            sg = ts[g[col_contact]]
            sh = ts[h[col_contact]]
            mg = sg >= 0
            mh = sh >= 0
            # keep arrays aligned by masking values instead of dropping entries
            rows_g.append(np.where(mg, sg + comp, 0))
            rows_h.append(np.where(mh, sh + comp, 0))
            cc.append(cols)
            vg.append(np.where(mg, tg[:, comp], 0.0))
            vh.append(np.where(mh, th[:, comp], 0.0))
            ce.append(col_contact)
        return CellPattern(
            np.concatenate(rows_g),
            np.concatenate(rows_h),
            np.concatenate(cc),
            np.concatenate(vg),
            np.concatenate(vh),
            np.concatenate(ce),
        )

    def _assemble(
        self, vals_h: np.ndarray, sparse: bool, dtype, with_g: bool = True
    ) -> np.ndarray | sp.csr_array:
        b = self._blocks
        vg = b.vals_g if with_g else np.zeros_like(b.vals_g)
        rows = np.concatenate([b.rows_g, b.rows_h])
        cols = np.concatenate([b.cols, b.cols])
        vals = np.concatenate([vg.astype(dtype), vals_h.astype(dtype)])
        m = sp.coo_array((vals, (rows, cols)), shape=self.shape).tocsr()
        m.sum_duplicates()
        return m if sparse else m.toarray()

    def matrix(self, k=None, sparse: bool | None = None) -> np.ndarray | sp.csr_array:
        """E(k).

        Parameters
        ----------
        k : array_like of length d, optional
            Cartesian wavevector; ``None`` or zero gives the real matrix E(0).
        sparse : bool, optional
            Return a ``scipy.sparse.csr_array``; default dense when the cell has at
            most ``DENSE_LIMIT`` unknowns.

        Returns
        -------
        ndarray or csr_array
            float64 for k = 0, complex128 otherwise.
        """
        a = self.array
        if sparse is None:
            sparse = a.n_unknowns > DENSE_LIMIT
        b = self._blocks
        if k is None or not np.any(k):
            return self._assemble(b.vals_h, sparse, np.float64)
        k = np.asarray(k, dtype=float)
        phase = np.exp(-1j * (a.translations @ k))
        return self._assemble(b.vals_h * phase[b.contact_of_entry], sparse, np.complex128)

    def derivative(self, k=None, sparse: bool | None = None) -> list:
        """dE/dk_b for b = 0..d-1 at wavevector k (complex)."""
        a = self.array
        if sparse is None:
            sparse = a.n_unknowns > DENSE_LIMIT
        b = self._blocks
        k = np.zeros(a.dimension) if k is None else np.asarray(k, dtype=float)
        R = a.translations
        phase = np.exp(-1j * (R @ k))
        out = []
        for comp in range(a.dimension):
            v = b.vals_h * (-1j * R[b.contact_of_entry, comp]) * phase[b.contact_of_entry]
            out.append(self._assemble(v, sparse, np.complex128, with_g=False))
        return out

    def first_order_real(self, sparse: bool = False) -> list:
        """Real matrices G_b with E(k) = E(0) - i sum_b k_b G_b + O(k^2)."""
        if not sparse:
            return [np.real(1j * D) for D in self.derivative(sparse=False)]
        return [(1j * D).real for D in self.derivative(sparse=True)]

    def stress_map(self) -> np.ndarray:
        """Love-Weber map: the d x d stress of a k = 0 force state, shape (d, d, unknowns).

        ``sigma = -(1/V) sum_c l_c (x) f_c`` (tensile positive); for a self-stress
        this equals the grain-sum of r (x) f and is symmetric.
        """
        a = self.array
        d = a.dimension
        C = a.n_contacts
        dp = a.unknowns_per_contact
        col_contact = np.repeat(np.arange(C), dp)
        local = np.arange(a.n_unknowns) - a.column_offsets[col_contact]
        dirs = np.where(
            a.friction[col_contact][:, None], np.eye(d)[local % d], a.normals[col_contact]
        )
        lv = a.branch_vectors[col_contact]
        return -np.einsum("ci,cj->ijc", lv, dirs) / a.volume

    def load_vector(self, forces=None, torques=None) -> np.ndarray:
        """Right-hand side rows for per-grain external forces (M, d) and torques."""
        a = self.array
        d = a.dimension
        F = np.zeros(a.n_equations)
        if forces is not None:
            F[: a.n_grains * d] = np.asarray(forces, dtype=float).reshape(-1)
        if torques is not None:
            t = np.asarray(torques, dtype=float).reshape(a.n_grains, -1)
            ts = self.torque_row_start
            for gi in np.flatnonzero(ts >= 0):
                F[ts[gi] : ts[gi] + a.torque_rows_per_grain] = t[gi] / a.length_scale
        return F
