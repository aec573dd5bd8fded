"""Periodic layer: the Bloch matrix E(k) and what follows from it.

:mod:`~granstress.periodic.equilibrium` (E(k), dense or sparse),
:mod:`~granstress.periodic.analysis` (k = 0 and first-order analysis: self-stresses,
supported stresses, the law, the class), :mod:`~granstress.periodic.characteristics`
(stress-transmission rays), :mod:`~granstress.periodic.closedforms` (the paper's
closed forms), :mod:`~granstress.periodic.mohr` (eq. 16) and
:mod:`~granstress.periodic.compression`.
"""

from granstress.periodic.analysis import PeriodicAnalysis, analyze

__all__ = ["PeriodicAnalysis", "analyze"]
