"""The one JSON conversion: numpy, non-finite floats, dataclasses, to_dict objects."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from granstress.core.serialize import dumps, to_jsonable


@dataclass
class _Point:
    xy: np.ndarray
    label: str


class _Custom:
    def to_dict(self) -> dict:
        return {"value": np.float32(1.5), "inf": np.inf}


def test_numpy_values_become_python_values():
    out = to_jsonable({"a": np.arange(3), 1: np.bool_(True), "m": np.eye(2), "i": np.int64(7)})
    assert out == {"a": [0, 1, 2], "1": True, "m": [[1.0, 0.0], [0.0, 1.0]], "i": 7}
    assert type(out["i"]) is int and type(out["1"]) is bool


def test_non_finite_floats_become_null_and_text_is_strict_json():
    text = dumps([np.nan, np.inf, -np.inf, 1.0])
    assert json.loads(text) == [None, None, None, 1.0]
    assert "NaN" not in text and "Infinity" not in text
    assert text.endswith("\n")


def test_dataclasses_and_to_dict_objects():
    assert to_jsonable(_Point(np.array([1.0, 2.0]), "p")) == {"xy": [1.0, 2.0], "label": "p"}
    assert to_jsonable(_Custom()) == {"value": 1.5, "inf": None}
    assert to_jsonable(complex(1, -2)) == {"re": 1.0, "im": -2.0}
    assert to_jsonable(Path("a/b")) == "a/b"


def test_objects_without_json_meaning_are_refused():
    with pytest.raises(TypeError, match="set"):
        to_jsonable({1, 2})
