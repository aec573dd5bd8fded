"""The ensemble store: a folder with the spec and one Parquet file per realisation.

Layout of ``DIR``::

    DIR/spec.json          the canonical spec and its SHA-256 (written first)
    DIR/spec.toml          the spec file as given (for the record)
    DIR/rows/<key>.parquet one row: one completed realisation (key = SHA-256 of its id)

Every file is written to a temporary name in the same folder, flushed to disk and
renamed into place (``os.replace`` is atomic), so a process killed at any moment
(``kill -9``) leaves either the whole file or none of it: at most the realisations
in flight are lost. Temporary files left by a killed writer are ignored and removed
by the next writer. A store refuses a spec other than its own.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from granstress.core.errors import InputError
from granstress.ensembles.spec import Spec, spec_from_canonical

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
    ]
)

#: Columns that depend on the machine and the moment, not on the spec.
TIMING_COLUMNS = ("build_s", "analyze_s")


def _atomic_write(path: Path, write) -> None:
    """Write through ``write(tmp_path)`` into a temporary file, fsync, rename."""
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        write(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    try:  # make the rename itself durable
        dfd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:  # pragma: no cover - folders that cannot be fsynced
        pass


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
        self.path = Path(path)
        self.rows_dir = self.path / "rows"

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
        except (OSError, json.JSONDecodeError) as exc:
            raise InputError("store", f"cannot read {str(self.spec_file)!r}: {exc}") from None
        if not isinstance(doc, dict) or doc.get("store_format") != STORE_FORMAT:
            raise InputError(
                "store", f"{str(self.spec_file)!r} is not a store spec of this version"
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
        if self.path.exists() and (not self.path.is_dir() or any(self.path.iterdir())):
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

    # ------------------------------------------------------------------ rows
    def _clean(self) -> None:
        for tmp in self.rows_dir.glob(".tmp-*"):
            tmp.unlink(missing_ok=True)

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
        """Ids of the realisations stored (completed or failed)."""
        if not self.rows_dir.is_dir():
            return set()
        files = sorted(p for p in self.rows_dir.glob("*.parquet") if not p.name.startswith("."))
        if not files:
            return set()
        return set(pq.read_table(files, columns=["id"]).column("id").to_pylist())

    def table(self) -> pa.Table:
        """Every stored row, sorted by id (a pyarrow table with :data:`SCHEMA`)."""
        if not self.rows_dir.is_dir():
            return SCHEMA.empty_table()
        files = sorted(p for p in self.rows_dir.glob("*.parquet") if not p.name.startswith("."))
        if not files:
            return SCHEMA.empty_table()
        t = pa.concat_tables([pq.read_table(f, schema=SCHEMA) for f in files])
        return t.sort_by("id")

    def rows(self) -> list[dict[str, Any]]:
        """Every stored row as a dict (``params`` decoded), sorted by id."""
        out = self.table().to_pylist()
        for r in out:
            r["params"] = json.loads(r["params"])
        return out

    def status(self) -> dict[str, int]:
        """``{"total", "done", "failed"}``: realisations of the spec, stored, failed."""
        doc = self.stored_spec()
        t = self.table().select(["error"])
        errors = t.column("error").to_pylist()
        return {
            "total": int(doc["total"]),
            "done": len(errors),
            "failed": sum(1 for e in errors if e is not None),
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
