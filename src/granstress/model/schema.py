"""The typed schema of an array document (pydantic, strict), read by :mod:`granstress.model.io`.

Kept in its own module so that writing an array (``granstress lattice``) does not
import pydantic: :mod:`granstress.model.io` imports this module only when it reads.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict

__all__: list[str] = []

_ITEM = ConfigDict(strict=True, allow_inf_nan=False, extra="forbid")


class _GrainDoc(BaseModel):
    """Schema of one grain."""

    model_config = _ITEM

    name: str
    center: list[float]
    radius: float | None = None
    source_id: str | int | None = None


class _ContactDoc(BaseModel):
    """Schema of one contact."""

    model_config = _ITEM

    between: list[str]
    offset: list[int]
    point: list[float]
    normal: list[float]
    friction: bool = False
    force: float | list[float] | None = None
    stiffness: float | list[float] | None = None


class _InteractionDoc(BaseModel):
    """Schema of the optional interaction record."""

    model_config = _ITEM

    law: str
    exponent: float | None = None
    energy_scale: float = 1.0
    tangential_ratio: float = 1.0


class _ArrayDoc(BaseModel):
    """Schema of a whole array document (unknown top-level fields are ignored)."""

    model_config = ConfigDict(strict=True, allow_inf_nan=False, extra="ignore")

    description: str = ""
    dimension: int
    lattice: list[list[float]]
    interaction: _InteractionDoc | None = None
    grains: list[_GrainDoc]
    contacts: list[_ContactDoc]


_ALLOWED_FIELDS = {
    "grains": ", ".join(_GrainDoc.model_fields),
    "contacts": ", ".join(_ContactDoc.model_fields),
    "interaction": ", ".join(_InteractionDoc.model_fields),
}
