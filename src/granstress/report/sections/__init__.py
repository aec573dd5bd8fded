"""The sections of the report, one module per claim of the paper, and their registry.

Each section module holds the science (functions that compute typed results with
granstress), the checks built from them and their formatting into text, tables
and figures; its ``compute(section, settings)`` fills a
:class:`~granstress.report.core.Section`. :data:`SECTIONS` lists them in the
order of the report.
"""

from __future__ import annotations

from granstress.report.core import SectionSpec
from granstress.report.sections import (
    classes,
    counting,
    cubic,
    disorder,
    elastic,
    fcc,
    forcelaws,
    friction,
    mohr,
    transmission,
    triangular,
)

#: Every section of the report, in order.
SECTIONS: tuple[SectionSpec, ...] = (
    SectionSpec(
        "counting",
        "Counting: minimal coordination and supported stresses",
        counting.PAPER,
        counting.compute,
    ),
    SectionSpec(
        "triangular",
        "2D frictionless aspherical grains: Tr(P.S) = 0",
        triangular.PAPER,
        triangular.compute,
    ),
    SectionSpec(
        "fcc",
        "3D distorted fcc: the six circuit equations",
        fcc.PAPER,
        fcc.compute,
    ),
    SectionSpec(
        "cubic",
        "Frictionless spheres on sheared cubic lattices: FPA iff orthogonal",
        cubic.PAPER,
        cubic.compute,
    ),
    SectionSpec(
        "friction",
        "Frictional honeycomb and diamond: DL at c = 0, linear law at c != 0",
        friction.PAPER,
        friction.compute,
    ),
    SectionSpec(
        "classes",
        "Universality classes: N:sigma + div T:sigma = 0",
        classes.PAPER,
        classes.compute,
    ),
    SectionSpec(
        "transmission",
        "Stress transmission: point-loaded slabs, rays and slab modes",
        transmission.PAPER,
        transmission.compute,
    ),
    SectionSpec(
        "mohr",
        "Discussion: mu of eq. 16 and the Mohr-Coulomb angle",
        mohr.PAPER,
        mohr.compute,
    ),
    SectionSpec(
        "disorder",
        "Disordered arrays: class and self-averaging",
        disorder.PAPER,
        disorder.compute,
    ),
    SectionSpec(
        "forcelaws",
        "Force laws: harmonic and Hertzian jammed packings against the geometry",
        forcelaws.PAPER,
        forcelaws.compute,
    ),
    SectionSpec("elastic", "Compliant grains: moduli, force law", elastic.PAPER, elastic.compute),
)

__all__ = ["SECTIONS"]
