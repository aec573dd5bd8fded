"""The ensemble store: a folder with the spec and one Parquet file per realisation.

Layout of ``DIR``::

    DIR/spec.json          the canonical spec and its SHA-256 (written last when created)
    DIR/spec.toml          the spec file as given (for the record)
    DIR/rows/<key>.parquet one row: one completed realisation (key = SHA-256 of its id)

Every file is written through :func:`granstress.core.atomic.atomic_path`: to a
hidden temporary in the same folder, flushed to disk and renamed into place, so a
process killed at any moment (``kill -9``) leaves either the whole file or none of
it: at most the realisations in flight are lost. Temporaries are never removed by
another run while they may be in use: a run removes only temporaries older than
:data:`STALE_SECONDS` (a row is written in milliseconds; such a file was left by a
killed writer), so two runs on one store do not break each other.

A folder left by a run killed while it was creating the store (only ``rows/``
without rows, ``spec.toml`` and temporaries) is taken over by the next run. A row
file that cannot be read (empty, truncated: a disk that filled up, a copy that
stopped) counts as not done, with a warning (:class:`DamagedRowsWarning`), and is
recomputed by the next run. A store refuses a spec other than its own.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import warnings
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from granstress.core.atomic import TEMPORARY_MARK, atomic_path
from granstress.core.errors import InputError
from granstress.ensembles.spec import Spec, spec_from_canonical

#: Temporaries older than this (seconds) are left by a killed writer and removed.
STALE_SECONDS = 600.0


class DamagedRowsWarning(UserWarning):
    """Row files of a store that cannot be read: counted as not done, recomputed."""


#: Version of the store layout.
STORE_FORMAT = 1

_LIST_F = pa.list_(pa.float64())

#: Columns of a row, in order.
SCHEMA = pa.schema(
    [
        ("id", pa.string()),
        ("family", pa.string()),
        ("kind", pa.string()),
        ("index", pa.int64()),
        ("seed", pa.int64()),
        ("params", pa.string()),
        ("dimension", pa.int64()),
        ("grains", pa.int64()),
        ("contacts", pa.int64()),
        ("unknowns", pa.int64()),
        ("equations", pa.int64()),
        ("rank", pa.int64()),
        ("self_stresses", pa.int64()),
        ("stress_dimension", pa.int64()),
        ("local_self_stresses", pa.int64()),
        ("class", pa.string()),
        ("N", pa.list_(_LIST_F)),
        ("differential", pa.int64()),
        ("rays", pa.list_(_LIST_F)),
        ("ray_angles_deg", _LIST_F),
        ("complex_roots", pa.int64()),
        ("elliptic", pa.bool_()),
        ("rank_gap", pa.float64()),
        ("rank_clear", pa.bool_()),
        ("build_s", pa.float64()),
        ("analyze_s", pa.float64()),
        ("error", pa.string()),
        ("e0_smallest", pa.float64()),
        ("e0_smallest_rel", pa.float64()),
        ("love_weber_rel", pa.float64()),
        ("law_sensitivity", pa.float64()),
        ("mechanism_s", pa.float64()),
    ]
)

#: Columns that depend on the machine and the moment, not on the spec.
TIMING_COLUMNS = ("build_s", "analyze_s", "mechanism_s")


def _atomic_write(path: Path, write) -> None:
    """Write through ``write(tmp_path)`` into a temporary beside ``path``, then rename."""
    with atomic_path(path, field="store") as tmp:
        write(tmp)


def _read_row(path: Path) -> pa.Table | None:
    """One row file as a table with :data:`SCHEMA` (missing columns null), or None
    when it cannot be read."""
    try:
        t = pq.read_table(path)
    except (pa.ArrowException, OSError, ValueError):
        return None
    cols = []
    for f in SCHEMA:
        if f.name in t.column_names:
            try:
                cols.append(t.column(f.name).cast(f.type))
            except (pa.ArrowException, ValueError):
                return None
        else:
            cols.append(pa.nulls(t.num_rows, f.type))
    if t.num_rows != 1:
        return None
    return pa.Table.from_arrays(cols, schema=SCHEMA)


def _key(rid: str) -> str:
    return hashlib.sha256(rid.encode()).hexdigest()[:32]


class Store:
    """An ensemble store folder.

    Parameters
    ----------
    path : str or pathlib.Path
        The folder (``--store DIR``).
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        text = os.fspath(path)
        if not str(text).strip():
            raise InputError("--store", "the folder name must not be empty")
        self.path = Path(path)
        self.rows_dir = self.path / "rows"
        #: Row files found damaged by the last read (names), warned about once each.
        self.damaged: list[str] = []

    # ------------------------------------------------------------------ spec
    @property
    def spec_file(self) -> Path:
        """``DIR/spec.json``."""
        return self.path / "spec.json"

    def exists(self) -> bool:
        """Whether the folder holds a store (its spec)."""
        return self.spec_file.is_file()

    def stored_spec(self) -> dict[str, Any]:
        """The canonical spec kept with the store, with its digest and the total.

        Raises
        ------
        InputError
            Field ``store`` when the folder is not a store.
        """
        if not self.exists():
            raise InputError("store", f"{str(self.path)!r} is not an ensemble store (no spec.json)")
        try:
            doc = json.loads(self.spec_file.read_text())
        except OSError as exc:
            raise InputError(
                "store", f"cannot read {str(self.spec_file)!r}: {exc.strerror or exc}"
            ) from None
        except ValueError:
            raise InputError("store", f"{str(self.spec_file)!r} is damaged (not JSON)") from None
        if not isinstance(doc, dict) or doc.get("store_format") != STORE_FORMAT:
            raise InputError(
                "store", f"{str(self.spec_file)!r} is not a store spec of this version"
            )
        total = doc.get("total")
        if (
            isinstance(total, bool)
            or not isinstance(total, int)
            or total < 0
            or not isinstance(doc.get("spec"), dict)
            or not isinstance(doc.get("digest"), str)
        ):
            raise InputError(
                "store", f"{str(self.spec_file)!r} is damaged (its total, spec or digest)"
            )
        return doc

    def spec(self) -> Spec:
        """The spec kept with the store (array files included)."""
        doc = self.stored_spec()
        return spec_from_canonical(doc["spec"], doc.get("arrays"))

    def open(self, spec: Spec, total: int, source: str | None = None) -> None:
        """Create the store for ``spec``, or check that an existing one holds the same spec.

        Parameters
        ----------
        spec : Spec
        total : int
            Number of realisations of the spec.
        source : str, optional
            The spec file's text, kept as ``spec.toml``.

        Raises
        ------
        InputError
            Field ``store``: the folder holds a store made by a different spec, or
            is a non-empty folder that is not a store.
        """
        if self.exists():
            old = self.stored_spec()
            if old.get("digest") != spec.digest():
                raise InputError(
                    "store",
                    f"{str(self.path)!r} holds an ensemble of a different spec "
                    f"({_difference(old.get('spec', {}), spec.canonical())}); "
                    "run the original spec, or use a new --store folder",
                )
            self.rows_dir.mkdir(exist_ok=True)
            return
        if self.path.exists() and (not self.path.is_dir() or not self._unfinished()):
            raise InputError(
                "store", f"{str(self.path)!r} exists and is not an ensemble store; use a new folder"
            )
        self.rows_dir.mkdir(parents=True, exist_ok=True)
        if source is not None:
            _atomic_write(self.path / "spec.toml", lambda tmp: Path(tmp).write_text(source))
        doc = {
            "store_format": STORE_FORMAT,
            "digest": spec.digest(),
            "total": int(total),
            "spec": spec.canonical(),
            "arrays": spec.arrays,
        }
        text = json.dumps(doc, indent=2, sort_keys=True) + "\n"
        _atomic_write(self.spec_file, lambda tmp: Path(tmp).write_text(text))

    def _unfinished(self) -> bool:
        """Whether the folder is empty, or what a run killed while creating the store
        leaves (``rows/`` without rows, ``spec.toml``, temporaries)."""
        for p in self.path.iterdir():
            if p.name == "spec.toml" and p.is_file():
                continue
            if TEMPORARY_MARK in p.name and p.is_file():
                continue
            if p.name == "rows" and p.is_dir() and not p.is_symlink():
                if all(TEMPORARY_MARK in q.name and q.is_file() for q in p.iterdir()):
                    continue
            return False
        return True

    # ------------------------------------------------------------------ rows
    def _clean(self, stale: float = STALE_SECONDS) -> int:
        """Remove temporaries older than ``stale`` seconds (left by killed writers);
        the number removed. Another run's temporaries in use are never touched."""
        now = time.time()
        removed = 0
        for folder in (self.rows_dir, self.path):
            if not folder.is_dir():
                continue
            for tmp in folder.glob(f"*{TEMPORARY_MARK}*"):
                try:
                    if now - tmp.stat().st_mtime > stale:
                        tmp.unlink()
                        removed += 1
                except OSError:
                    pass
        return removed

    def _files(self) -> list[Path]:
        if not self.rows_dir.is_dir():
            return []
        return sorted(
            p
            for p in self.rows_dir.glob("*.parquet")
            if not p.name.startswith(".") and TEMPORARY_MARK not in p.name
        )

    def _tables(self) -> list[pa.Table]:
        """Every readable row file; damaged ones are warned about and skipped."""
        out, bad = [], []
        for f in self._files():
            t = _read_row(f)
            if t is None:
                bad.append(f.name)
            else:
                out.append(t)
        new = [b for b in bad if b not in self.damaged]
        self.damaged = bad
        if new:
            warnings.warn(
                f"{len(bad)} row file(s) of {str(self.path)!r} cannot be read "
                f"(empty or truncated: {', '.join(bad[:3])}{' ...' if len(bad) > 3 else ''}); "
                "counted as not done, a run recomputes them",
                DamagedRowsWarning,
                stacklevel=3,
            )
        return out

    def write(self, row: dict[str, Any]) -> Path:
        """Store one completed realisation atomically.

        Parameters
        ----------
        row : dict
            Columns of :data:`SCHEMA` (missing ones are null).

        Returns
        -------
        pathlib.Path
            The file written.
        """
        table = pa.Table.from_pylist([{k: row.get(k) for k in SCHEMA.names}], schema=SCHEMA)
        path = self.rows_dir / f"{_key(row['id'])}.parquet"
        _atomic_write(path, lambda tmp: pq.write_table(table, tmp))
        return path

    def done_ids(self) -> set[str]:
        """Ids of the realisations stored (completed or failed); unreadable files
        do not count."""
        return {t.column("id")[0].as_py() for t in self._tables()}

    def table(self) -> pa.Table:
        """Every stored row, sorted by id (a pyarrow table with :data:`SCHEMA`)."""
        tables = self._tables()
        if not tables:
            return SCHEMA.empty_table()
        return pa.concat_tables(tables).sort_by("id")

    def rows(self) -> list[dict[str, Any]]:
        """Every stored row as a dict (``params`` decoded), sorted by id."""
        out = self.table().to_pylist()
        for r in out:
            r["params"] = json.loads(r["params"])
        return out

    def status(self) -> dict[str, int]:
        """``{"total", "done", "failed", "damaged"}``: realisations of the spec, stored,
        failed, and row files that cannot be read (not counted as done)."""
        doc = self.stored_spec()
        t = self.table().select(["error"])
        errors = t.column("error").to_pylist()
        return {
            "total": int(doc["total"]),
            "done": len(errors),
            "failed": sum(1 for e in errors if e is not None),
            "damaged": len(self.damaged),
        }


def _difference(old: dict[str, Any], new: dict[str, Any]) -> str:
    """A short account of what differs between two canonical specs."""
    of = {f.get("name"): f for f in old.get("families", [])}
    nf = {f.get("name"): f for f in new.get("families", [])}
    if set(of) != set(nf):
        return f"families {sorted(of)} stored, {sorted(nf)} given"
    for name in nf:
        a, b = of[name], nf[name]
        for k in sorted(set(a) | set(b)):
            if a.get(k) != b.get(k):
                return f"family {name!r}: {k} was {a.get(k)!r}, now {b.get(k)!r}"
    if old.get("files") != new.get("files"):
        return "an array file changed"
    return "the spec changed"
