"""Strict reading of array documents (granstress.model.io)."""

from __future__ import annotations

import copy
import io
import json
import sys
from pathlib import Path

import numpy as np
import pytest

import granstress.model.io as gio
from granstress.core.errors import InputError
from granstress.model.array import ArrayBuilder, PeriodicArray
from granstress.model.io import array_from_dict, array_to_dict, dumps_array, load_array, loads_array

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
NAMES = ("triangular-frictionless", "honeycomb-frictional", "cubic-spheres")


def example_path(name: str) -> Path:
    path = EXAMPLES / f"{name}.json"
    return path


def square_doc() -> dict:
    """A valid 2D document: one grain on a square lattice plus a second grain."""
    return {
        "description": "test",
        "dimension": 2,
        "lattice": [[1.0, 0.0], [0.0, 1.0]],
        "grains": [{"name": "A", "center": [0.0, 0.0]}, {"name": "B", "center": [0.5, 0.5]}],
        "contacts": [
            {"between": ["A", "A"], "offset": [1, 0], "point": [0.5, 0.0], "normal": [1, 0]},
            {"between": ["A", "A"], "offset": [0, 1], "point": [0.0, 0.5], "normal": [0, 1]},
            {
                "between": ["A", "B"],
                "offset": [0, 0],
                "point": [0.25, 0.25],
                "normal": [1.0, 1.0],
                "friction": True,
            },
        ],
    }


def random_array(seed: int, d: int) -> PeriodicArray:
    """A random (not necessarily physical) array with mixed friction, seeded."""
    rng = np.random.default_rng(seed)
    lat = np.eye(d) + 0.3 * rng.normal(size=(d, d))
    b = ArrayBuilder(lat, description=f"random {seed}")
    M = int(rng.integers(1, 4))
    names = [f"g{i}" for i in range(M)]
    for nm in names:
        b.add_grain(nm, rng.normal(size=d))
    for _ in range(int(rng.integers(2, 7))):
        g, h = rng.choice(names, size=2)
        off = rng.integers(-2, 3, size=d)
        if g == h and not off.any():
            off[0] = 1
        b.add_contact(
            str(g),
            str(h),
            off.tolist(),
            rng.normal(size=d),
            rng.normal(size=d),
            bool(rng.integers(0, 2)),
        )
    return b.build()


def assert_same(a: PeriodicArray, b: PeriodicArray) -> None:
    assert a.description == b.description
    assert a.names == b.names
    np.testing.assert_array_equal(a.lattice, b.lattice)
    np.testing.assert_array_equal(a.centers, b.centers)
    np.testing.assert_array_equal(a.between, b.between)
    np.testing.assert_array_equal(a.offsets, b.offsets)
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_allclose(a.normals, b.normals, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(a.friction, b.friction)


# ---------------------------------------------------------------------- round trips
@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("d", [2, 3])
def test_round_trip_dict_and_json(seed: int, d: int) -> None:
    arr = random_array(seed, d)
    back = array_from_dict(array_to_dict(arr))
    assert_same(arr, back)
    assert_same(arr, loads_array(dumps_array(arr)))
    assert_same(arr, loads_array(dumps_array(arr, indent=None).encode()))
    # the written document is plain JSON types, accepted by the strict reader
    assert json.loads(dumps_array(arr)) == array_to_dict(arr)


@pytest.mark.parametrize("name", NAMES)
def test_examples_round_trip(name: str) -> None:
    path = example_path(name)
    arr = load_array(path)
    raw = json.loads(path.read_text())
    assert arr.n_grains == len(raw["grains"])
    assert arr.n_contacts == len(raw["contacts"])
    assert arr.description == raw["description"]
    np.testing.assert_array_equal(arr.lattice, np.array(raw["lattice"]))
    assert_same(arr, array_from_dict(array_to_dict(arr)))


def test_toml_same_as_json(tmp_path: Path) -> None:
    text = """
description = "test"
dimension = 2
lattice = [[1.0, 0.0], [0.0, 1.0]]

[[grains]]
name = "A"
center = [0.0, 0.0]

[[grains]]
name = "B"
center = [0.5, 0.5]

[[contacts]]
between = ["A", "A"]
offset = [1, 0]
point = [0.5, 0.0]
normal = [1, 0]

[[contacts]]
between = ["A", "A"]
offset = [0, 1]
point = [0.0, 0.5]
normal = [0, 1]

[[contacts]]
between = ["A", "B"]
offset = [0, 0]
point = [0.25, 0.25]
normal = [1.0, 1.0]
friction = true
"""
    ref = array_from_dict(square_doc())
    assert_same(ref, loads_array(text, fmt="toml"))
    f = tmp_path / "a.toml"
    f.write_text(text)
    assert_same(ref, load_array(f))
    with pytest.raises(InputError) as exc:
        loads_array(text.replace("offset = [1, 0]", "offset = [1, 0.5]"), fmt="toml")
    assert str(exc.value) == "contacts[0].offset[1]: must be an integer, got 0.5"
    with pytest.raises(InputError, match=r"^file: not valid TOML \("):
        loads_array("dimension = = 2", fmt="toml")
    with pytest.raises(InputError, match=r"^lattice\[0\]\[0\]: must be a finite number"):
        loads_array(text.replace("[[1.0, 0.0]", "[[nan, 0.0]"), fmt="toml")


def test_normals_normalised_and_defaults() -> None:
    doc = square_doc()
    del doc["description"]
    arr = array_from_dict(doc)
    assert arr.description == ""
    np.testing.assert_allclose(arr.normals[2], [2**-0.5, 2**-0.5])
    assert arr.friction.tolist() == [False, False, True]
    assert arr.between.tolist() == [[0, 0], [0, 0], [0, 1]]


def test_stdin(monkeypatch: pytest.MonkeyPatch) -> None:
    text = json.dumps(square_doc())
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(text.encode())))
    assert_same(array_from_dict(square_doc()), load_array("-"))


def test_bom_tolerated() -> None:
    text = "\ufeff" + json.dumps(square_doc())
    assert loads_array(text).n_contacts == 3
    assert loads_array(text.encode("utf-8")).n_contacts == 3


def test_unknown_top_level_field_allowed_but_not_inside_items() -> None:
    doc = square_doc()
    doc["units"] = "mm"
    assert array_from_dict(doc).n_grains == 2
    doc["contacts"][1]["frition"] = True
    with pytest.raises(InputError) as exc:
        array_from_dict(doc)
    assert exc.value.field == "contacts[1].frition"
    assert exc.value.message.startswith("unknown field")


def test_optional_fields_accepted_and_do_not_change_the_array() -> None:
    doc = square_doc()
    plain = array_from_dict(doc)
    doc["grains"][0]["radius"] = 0.5
    doc["grains"][0]["source_id"] = 17
    doc["grains"][1]["source_id"] = "p-2"
    doc["contacts"][0]["force"] = 1.25
    doc["contacts"][2]["force"] = [0.5, -0.25]
    assert_same(array_from_dict(doc), plain)


@pytest.mark.parametrize(
    ("mutate", "expected"),
    [
        ((0, "force", [1.0, 0.0]), "contacts[0].force: must be one number phi"),
        ((2, "force", 1.0), "contacts[2].force: must be 2 numbers"),
        ((2, "force", [1.0]), "contacts[2].force: must have length 2"),
        ((0, "force", "x"), "contacts[0].force: must be a number (frictionless contact) or d"),
    ],
)
def test_bad_measured_force(mutate: tuple, expected: str) -> None:
    doc = square_doc()
    c, key, value = mutate
    doc["contacts"][c][key] = value
    with pytest.raises(InputError) as exc:
        array_from_dict(doc)
    assert str(exc.value).startswith(expected)


@pytest.mark.parametrize(
    ("key", "value", "expected"),
    [
        ("radius", 0.0, "grains[0].radius: must be positive"),
        ("radius", True, "grains[0].radius: must be a number"),
        ("source_id", 1.5, "grains[0].source_id: must be a string or an integer"),
    ],
)
def test_bad_grain_information(key: str, value: object, expected: str) -> None:
    doc = square_doc()
    doc["grains"][0][key] = value
    with pytest.raises(InputError) as exc:
        array_from_dict(doc)
    assert str(exc.value).startswith(expected)


# ---------------------------------------------------------------------- malformed input
def _set(path: tuple, value: object):
    def mutate(doc: dict) -> dict:
        node = doc
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
        return doc

    return mutate


def _delete(path: tuple):
    def mutate(doc: dict) -> dict:
        node = doc
        for key in path[:-1]:
            node = node[key]
        del node[path[-1]]
        return doc

    return mutate


MALFORMED = [
    (_delete(("lattice",)), "lattice: required field is missing"),
    (_delete(("contacts", 1, "normal")), "contacts[1].normal: required field is missing"),
    (_set(("dimension",), 4), "dimension: must be 2 or 3, got 4"),
    (_set(("dimension",), "2"), 'dimension: must be an integer, got "2"'),
    (_set(("dimension",), 2.0), "dimension: must be an integer, got 2.0"),
    (_set(("dimension",), 3), "lattice: must have 3 lattice vectors (dimension 3), got 2"),
    (_set(("lattice", 1), [0.0, 1.0, 0.0]), "lattice[1]: must have length 2 (dimension 2), got 3"),
    (
        _set(("lattice",), [[1.0, 2.0], [2.0, 4.0]]),
        "lattice: lattice vectors are linearly dependent (singular lattice)",
    ),
    (_set(("lattice", 0, 1), "0"), 'lattice[0][1]: must be a number, got "0"'),
    (_set(("lattice", 0, 1), True), "lattice[0][1]: must be a number, got true"),
    (_set(("lattice", 0, 0), float("inf")), "lattice[0][0]: must be a finite number"),
    (_set(("grains",), []), "grains: at least one grain is required"),
    (_set(("grains",), {"A": [0, 0]}), "grains: must be a list, got an object"),
    (_set(("grains", 1), "B"), 'grains[1]: must be an object, got "B"'),
    (_set(("grains", 1, "name"), "A"), "grains[1].name: duplicate grain name 'A'"),
    (_set(("grains", 1, "name"), ""), "grains[1].name: must be a non-empty string"),
    (_set(("grains", 0, "center"), [0.0]), "grains[0].center: must have length 2"),
    (_set(("contacts",), []), "contacts: at least one contact is required"),
    (
        _set(("contacts", 2, "normal"), [0.0, 0.0]),
        "contacts[2].normal: must not be the zero vector",
    ),
    (_set(("contacts", 2, "normal"), [1.0]), "contacts[2].normal: must have length 2"),
    (_set(("contacts", 1, "point"), [0, 0, 0]), "contacts[1].point: must have length 2"),
    (_set(("contacts", 0, "offset", 1), 1.5), "contacts[0].offset[1]: must be an integer, got 1.5"),
    (_set(("contacts", 0, "offset", 1), "1"), 'contacts[0].offset[1]: must be an integer, got "1"'),
    (
        _set(("contacts", 0, "offset", 0), True),
        "contacts[0].offset[0]: must be an integer, got true",
    ),
    (_set(("contacts", 0, "offset"), [1, 0, 0]), "contacts[0].offset: must have length 2"),
    (_set(("contacts", 0, "offset", 0), 10**12), "contacts[0].offset[0]: out of range"),
    (_set(("contacts", 1, "between", 0), "Q"), "contacts[1].between[0]: unknown grain 'Q'"),
    (_set(("contacts", 1, "between"), ["A"]), "contacts[1].between: must name exactly 2 grains"),
    (_set(("contacts", 1, "between", 1), 0), "contacts[1].between[1]: must be a string, got 0"),
    (_set(("contacts", 2, "friction"), 1), "contacts[2].friction: must be true or false, got 1"),
    (_set(("contacts", 2, "friction"), "true"), "contacts[2].friction: must be true or false"),
    (
        _set(("contacts", 0, "offset"), [0, 0]),
        "contacts[0].offset: grain 'A' cannot touch itself in its own cell (offset 0)",
    ),
    (_set(("description",), None), "description: must be a string, got null"),
    (
        lambda d: {**d, "contacts": d["contacts"] + [copy.deepcopy(d["contacts"][0])]},
        "contacts[3]: same contact as contacts[0]",
    ),
    (
        # contacts[0] seen from the other side: A at offset (-1, 0), point moved there
        lambda d: {
            **d,
            "contacts": d["contacts"]
            + [{"between": ["A", "A"], "offset": [-1, 0], "point": [-0.5, 0.0], "normal": [-1, 0]}],
        },
        "contacts[3]: same contact as contacts[0]",
    ),
]


@pytest.mark.parametrize(("mutate", "expected"), MALFORMED)
def test_malformed_dict(mutate, expected: str) -> None:
    doc = mutate(square_doc())
    with pytest.raises(InputError) as exc:
        array_from_dict(doc)
    text = str(exc.value)
    assert text.startswith(expected), text
    assert "\n" not in text
    assert text == f"{exc.value.field}: {exc.value.message}"


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (
            '{"dimension": 2,\n "lattice": [[1, 0]\n [0, 1]]}',
            "file: not valid JSON (line 3, column 2: Expecting ',' delimiter)",
        ),
        ("", "file: not valid JSON (line 1, column 1"),
        ("[1, 2]", "file: the top level must be an object, got a list"),
        ('"text"', 'file: the top level must be an object, got "text"'),
        ('{"dimension": 2, "dimension": 3}', "file: duplicate key 'dimension'"),
        ("[" * 100000 + "]" * 100000, "file: nested too deeply"),
    ],
)
def test_malformed_text(text: str, expected: str) -> None:
    with pytest.raises(InputError) as exc:
        loads_array(text)
    assert str(exc.value).startswith(expected), str(exc.value)
    assert "\n" not in str(exc.value)


def test_nan_literal_rejected_with_path() -> None:
    text = dumps_array(array_from_dict(square_doc())).replace(
        '"point": [\n        0.5', '"point": [\n        NaN', 1
    )
    assert "NaN" in text
    with pytest.raises(InputError) as exc:
        loads_array(text)
    assert (
        str(exc.value) == "contacts[0].point[0]: must be a finite number (no NaN or inf), got NaN"
    )
    with pytest.raises(InputError, match=r"^lattice\[0\]\[0\]: must be a finite number"):
        loads_array(text.replace("1.0", "Infinity", 1))
    with pytest.raises(InputError, match=r"^lattice\[0\]\[0\]: must be a finite number"):
        loads_array(text.replace("1.0", "1e999", 1))


def test_bad_bytes_and_bad_format() -> None:
    with pytest.raises(InputError, match=r"^file: not valid UTF-8 text \(byte 1\)$"):
        loads_array(b'{\xff"dimension": 2}')
    with pytest.raises(InputError, match=r"^format: must be one of json, toml"):
        loads_array("{}", fmt="yaml")


def test_unreadable_files(tmp_path: Path) -> None:
    missing = tmp_path / "nope.json"
    with pytest.raises(InputError) as exc:
        load_array(missing)
    assert str(exc.value) == f"file: cannot read {str(missing)!r}: No such file or directory"
    with pytest.raises(InputError, match=r"^file: cannot read .*: Is a directory$"):
        load_array(tmp_path)


def test_names_with_control_characters_stay_on_one_line() -> None:
    doc = square_doc()
    doc["contacts"][0]["between"][1] = "bad\nname"
    with pytest.raises(InputError) as exc:
        array_from_dict(doc)
    assert str(exc.value) == "contacts[0].between[1]: unknown grain 'bad\\nname'"


def test_unexpected_errors_become_input_errors(monkeypatch: pytest.MonkeyPatch) -> None:
    def broken(**kwargs):
        raise RuntimeError("boom\nsecond line")

    monkeypatch.setattr(gio, "PeriodicArray", broken)
    with pytest.raises(InputError) as exc:
        array_from_dict(square_doc())
    assert exc.value.field == "file"
    assert str(exc.value) == "file: could not be read (RuntimeError: boom second line)"


def test_model_input_errors_are_passed_on(monkeypatch: pytest.MonkeyPatch) -> None:
    def strict(**kwargs):
        raise InputError("grains[].center", "must contain\nfinite numbers")

    monkeypatch.setattr(gio, "PeriodicArray", strict)
    with pytest.raises(InputError) as exc:
        array_from_dict(square_doc())
    assert str(exc.value) == "grains[].center: must contain finite numbers"


JUNK = [None, True, False, 0, -1, 1.5, float("nan"), "x", "", [], [1], {}, {"a": 1}, 10**30]


def _leaves(node, path=()):
    yield path
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _leaves(v, (*path, i))


def test_random_corruptions_only_raise_input_errors() -> None:
    """Replace or delete random parts of a valid document: never anything but InputError."""
    rng = np.random.default_rng(1234)
    base = square_doc()
    paths = [p for p in _leaves(base) if p]
    failures = 0
    for _ in range(400):
        doc = copy.deepcopy(base)
        for _ in range(int(rng.integers(1, 3))):
            path = paths[int(rng.integers(len(paths)))]
            node = doc
            try:
                for key in path[:-1]:
                    node = node[key]
                if rng.random() < 0.2 and isinstance(node, dict):
                    node.pop(path[-1], None)
                else:
                    node[path[-1]] = copy.deepcopy(JUNK[int(rng.integers(len(JUNK)))])
            except (KeyError, IndexError, TypeError):
                continue  # an earlier corruption removed the parent
        try:
            array_from_dict(doc)
        except InputError as exc:
            failures += 1
            assert "\n" not in str(exc)
            assert exc.field
    assert failures > 300


# ---------------------------------------------------------------------- optional fields kept
def test_optional_fields_are_kept_and_written_back() -> None:
    doc = square_doc()
    doc["grains"][0]["radius"] = 0.5
    doc["grains"][0]["source_id"] = 17
    doc["grains"][1]["source_id"] = "p-2"
    doc["contacts"][0]["force"] = 1.25
    doc["contacts"][2]["force"] = [0.5, -0.25]
    arr = array_from_dict(doc)
    assert arr.radii is not None and arr.radii[0] == 0.5 and np.isnan(arr.radii[1])
    assert arr.source_ids == (17, "p-2")
    # a mixed array keeps force vectors: the frictionless one is phi times its normal
    assert arr.forces is not None and arr.forces.shape == (3, 2)
    np.testing.assert_allclose(arr.forces[0], [1.25, 0.0])
    assert np.all(np.isnan(arr.forces[1]))
    np.testing.assert_allclose(arr.forces[2], [0.5, -0.25])
    out = array_to_dict(arr)
    assert out["grains"][0]["radius"] == 0.5 and "radius" not in out["grains"][1]
    assert out["grains"][0]["source_id"] == 17 and out["grains"][1]["source_id"] == "p-2"
    assert out["contacts"][0]["force"] == 1.25
    assert "force" not in out["contacts"][1]
    assert out["contacts"][2]["force"] == [0.5, -0.25]
    again = array_from_dict(json.loads(json.dumps(out)))
    np.testing.assert_array_equal(again.forces, arr.forces)
    assert again.source_ids == arr.source_ids


def test_frictionless_forces_are_numbers_per_contact() -> None:
    doc = square_doc()
    doc["contacts"][2]["friction"] = False
    for c, phi in enumerate([1.0, -2.0, 0.5]):
        doc["contacts"][c]["force"] = phi
    arr = array_from_dict(doc)
    assert arr.forces is not None and arr.forces.shape == (3,)
    np.testing.assert_array_equal(arr.forces, [1.0, -2.0, 0.5])
    np.testing.assert_allclose(arr.force_vectors[2], 0.5 * np.array([1.0, 1.0]) / np.sqrt(2))
    assert [c["force"] for c in array_to_dict(arr)["contacts"]] == [1.0, -2.0, 0.5]


@pytest.mark.parametrize("seed", range(3))
def test_without_optional_fields_the_output_is_unchanged(seed: int) -> None:
    out = array_to_dict(random_array(seed, 2))
    assert all(set(g) == {"name", "center"} for g in out["grains"])
    assert all("force" not in c for c in out["contacts"])


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("chunk", [1, 2, 4096])
def test_streamed_json_is_the_compact_document(seed: int, chunk: int) -> None:
    arr = random_array(seed, 2 + seed % 2)
    if seed % 2:
        doc = array_to_dict(arr)
        doc["grains"][0]["radius"] = 0.25
        doc["grains"][-1]["source_id"] = 9
        for c, con in enumerate(doc["contacts"]):
            con["force"] = [0.5, -1.0, 0.25][: len(con["normal"])] if con["friction"] else 1.0 + c
        arr = array_from_dict(doc)
    out = io.StringIO()
    gio.write_array(arr, out, chunk=chunk)
    assert out.getvalue() == dumps_array(arr, indent=None)
    assert_same(loads_array(out.getvalue()), arr)
