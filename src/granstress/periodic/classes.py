"""The stress-transmission classes of a periodic array and what each one means.

:attr:`granstress.periodic.analysis.PeriodicAnalysis.class_` names the class; this
module says what the name means, in one place for the library, the command line
and the report (``docs/theory.md`` has the derivations).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["CLASSES", "CLASS_MEANINGS", "ClassMeaning", "meaning"]

#: Every class :class:`~granstress.periodic.analysis.PeriodicAnalysis` can report.
CLASSES = ("GL", "FPA", "DL", "mixed", "hyperstatic", "hypostatic", "degenerate")


@dataclass(frozen=True)
class ClassMeaning:
    """One class and what it means.

    Attributes
    ----------
    name : str
        ``"GL"``, ``"FPA"``, ``"DL"``, ``"mixed"``, ``"hyperstatic"``, ``"hypostatic"``
        or ``"degenerate"``.
    meaning : str
        One line: which stresses the array supports, or why there is no law.
    statically_determinate : bool
        Unknowns equal equations (the classes with a constitutive law from statics).
    """

    name: str
    meaning: str
    statically_determinate: bool

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {
            "name": self.name,
            "meaning": self.meaning,
            "statically_determinate": self.statically_determinate,
        }


#: Class name -> its meaning.
CLASS_MEANINGS: dict[str, ClassMeaning] = {
    c.name: c
    for c in (
        ClassMeaning(
            "GL",
            "linear constitutive law: d supported stresses, the isotropic one not among them",
            True,
        ),
        ClassMeaning(
            "FPA", "fixed principal axes: d supported stresses including the isotropic one", True
        ),
        ClassMeaning(
            "DL",
            "every symmetric stress supported; differential constitutive law at first order",
            True,
        ),
        ClassMeaning("mixed", "d < stress dimension < d(d+1)/2", True),
        ClassMeaning("hyperstatic", "more unknowns than equations", False),
        ClassMeaning("hypostatic", "fewer unknowns than equations", False),
        ClassMeaning("degenerate", "fewer than d supported stresses", True),
    )
}


def meaning(name: str) -> str:
    """The one-line meaning of a class (``""`` for a name that is no class)."""
    c = CLASS_MEANINGS.get(name)
    return c.meaning if c is not None else ""
