"""Helpers of the ensemble tests: tiny specs and store comparison."""

from __future__ import annotations

from pathlib import Path

from granstress.ensembles.store import TIMING_COLUMNS, Store

#: Two lattices, two sizes, two amplitudes, a few realisations: tiny cells, seconds.
TINY = """
[[family]]
name = "tri"
kind = "perturbed-supercell"
array = "triangular"
array_params = { seed = 2 }
supercells = [[2, 2], [3, 3]]
amplitudes = [0.02, 0.1]
realisations = 2
seed = 1

[[family]]
name = "honey"
kind = "perturbed-supercell"
array = "honeycomb"
array_params = { c = [0.06, -0.04], seed = 3 }
supercells = [[2, 2]]
amplitudes = [0.05]
realisations = 2
seed = 5
"""

#: Realisations of TINY.
TINY_TOTAL = 2 * 2 * 2 + 2

#: Slower realisations (for a run to be killed in the middle).
SLOW = """
[[family]]
name = "tri"
kind = "perturbed-supercell"
array = "triangular"
array_params = { seed = 4 }
supercells = [[7, 7]]
amplitudes = [0.05]
realisations = 12
seed = 3
"""


def write(tmp: Path, text: str, name: str = "spec.toml") -> Path:
    path = tmp / name
    path.write_text(text)
    return path


def contents(store: Store | Path | str) -> list[dict]:
    """Every stored row without the timing columns (what a spec determines)."""
    st = store if isinstance(store, Store) else Store(store)
    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in st.rows()]
