"""Ensembles of disordered arrays: specs, deterministic realisations, a Parquet
store and a runner on Dask ``distributed``, and their statistics.

Layer between :mod:`granstress.transmission` and the plots, report and command
line: :mod:`~granstress.ensembles.spec` (the TOML spec),
:mod:`~granstress.ensembles.realisation` (one realisation: seed, array, analysis),
:mod:`~granstress.ensembles.store` (one Parquet file per realisation, written
atomically), :mod:`~granstress.ensembles.runner` (``run`` on a local cluster or a
running scheduler) and :mod:`~granstress.ensembles.summary` (class frequencies,
spreads and their scaling with the cell size).
"""

from granstress.ensembles.realisation import Realisation, build, find, realisations
from granstress.ensembles.runner import RunResult, run
from granstress.ensembles.spec import Spec, load_spec, parse_spec
from granstress.ensembles.store import Store
from granstress.ensembles.summary import Summary, summarise

__all__ = [
    "Realisation",
    "RunResult",
    "Spec",
    "Store",
    "Summary",
    "build",
    "find",
    "load_spec",
    "parse_spec",
    "realisations",
    "run",
    "summarise",
]
