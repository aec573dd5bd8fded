"""granstress.ensembles.spec: the TOML spec, validated with one-line errors naming the field."""

from __future__ import annotations

import json

import pytest
from ensemblespecs import TINY, write

from granstress.core.errors import InputError
from granstress.ensembles.spec import load_spec, parse_spec, spec_from_canonical
from granstress.model.generators import honeycomb
from granstress.model.io import dumps_array


def test_a_valid_spec_and_its_canonical_form():
    spec = parse_spec(TINY)
    assert [f.name for f in spec.families] == ["tri", "honey"]
    tri = spec.family("tri")
    assert tri.supercells == [[2, 2], [3, 3]] and tri.amplitudes == [0.02, 0.1]
    # the canonical form is plain JSON and survives a round trip with its digest
    canon = json.loads(json.dumps(spec.canonical()))
    assert spec_from_canonical(canon).digest() == spec.digest()
    # any change of a parameter changes the digest
    assert parse_spec(TINY.replace("seed = 5", "seed = 6")).digest() != spec.digest()


BAD = [
    ("amplitudes = [0.02, 0.1]", "amplitudes = [0.02, -0.1]", "family[0].amplitudes[1]"),
    ("amplitudes = [0.02, 0.1]", "amplitudes = [0.02, 0.7]", "family[0].amplitudes[1]"),
    ("amplitudes = [0.02, 0.1]", "amplitudes = []", "family[0].amplitudes"),
    ("realisations = 2\nseed = 1", "realisations = 2.5\nseed = 1", "family[0].realisations"),
    ("realisations = 2\nseed = 1", "realisations = true\nseed = 1", "family[0].realisations"),
    ("realisations = 2\nseed = 1", "realisations = 0\nseed = 1", "family[0].realisations"),
    ("realisations = 2\nseed = 1", "seed = 1", "family[0].realisations"),
    ("realisations = 2\nseed = 1", "realisations = 2\nseed = -1", "family[0].seed"),
    ('kind = "perturbed-supercell"', 'kind = "lattice"', "family[0].kind"),
    ("supercells = [[2, 2], [3, 3]]", "supercells = [[2, 2], [3]]", "family[0].supercells[1]"),
    ("supercells = [[2, 2], [3, 3]]", "supercells = [[2, 0]]", "family[0].supercells[0][1]"),
    ("supercells = [[2, 2], [3, 3]]", "supercells = [[2, 2], [2, 2]]", "family[0].supercells"),
    ('array = "triangular"', 'array = "no-such-file.json"', "family[0].array"),
    ("array_params = { seed = 2 }", "array_params = { tilt = 2 }", "family[0].array_params.tilt"),
    ("array_params = { seed = 2 }", "array_params = { seed = -2 }", "family[0].array_params.seed"),
    ('name = "honey"', 'name = "tri"', "family[1].name"),
    ('name = "honey"', 'name = "a b"', "family[1].name"),
    ("seed = 5", "seed = 5\nsupercell = [2, 2]", "family[1].supercell"),
]


@pytest.mark.parametrize(("old", "new", "field"), BAD)
def test_bad_fields_give_one_line_naming_the_field(old, new, field):
    assert old in TINY
    with pytest.raises(InputError) as exc:
        parse_spec(TINY.replace(old, new, 1))
    assert exc.value.field == field
    assert len(str(exc.value).splitlines()) == 1


def test_not_toml_and_not_a_list_of_families(tmp_path):
    for text, field in (("x = ", "spec"), ("[family]\nname = 'a'\n", "family"), ("", "family")):
        with pytest.raises(InputError) as exc:
            parse_spec(text)
        assert exc.value.field == field
    with pytest.raises(InputError) as exc:
        load_spec(tmp_path / "missing.toml")
    assert exc.value.field == "spec"


def test_jammed_families_are_validated():
    base = '[[family]]\nname = "j"\nkind = "jammed"\nrealisations = 1\n'
    for body, field in (
        ("dimension = 4\ngrains = [16]\npressures = [0.01]\n", "family[0].dimension"),
        ("dimension = 2\ngrains = [2]\npressures = [0.01]\n", "family[0].grains[0]"),
        ("dimension = 2\ngrains = [16]\npressures = [0]\n", "family[0].pressures[0]"),
        ('dimension = 2\ngrains = [16]\npressures = [0.1]\nlaw = "x"\n', "family[0].law"),
    ):
        with pytest.raises(InputError) as exc:
            parse_spec(base + body)
        assert exc.value.field == field
    spec = parse_spec(base + "dimension = 2\ngrains = [16, 32]\npressures = [0.01]\n")
    assert spec.family("j").law == "harmonic"


def test_an_array_file_is_read_relative_to_the_spec_and_hashed(tmp_path):
    (tmp_path / "hc.json").write_text(dumps_array(honeycomb(c=(0.05, 0.0), seed=1)))
    text = TINY.replace('array = "honeycomb"', 'array = "hc.json"').replace(
        "array_params = { c = [0.06, -0.04], seed = 3 }\n", ""
    )
    spec = load_spec(write(tmp_path, text))
    assert set(spec.files) == {"hc.json"} and "honey" in spec.arrays
    digest = spec.digest()
    (tmp_path / "hc.json").write_text(dumps_array(honeycomb(c=(0.05, 0.01), seed=1)))
    assert load_spec(tmp_path / "spec.toml").digest() != digest
    with pytest.raises(InputError) as exc:
        load_spec(
            write(tmp_path, text.replace('"hc.json"', '"hc.json"\narray_params = { seed = 1 }'))
        )
    assert exc.value.field == "family[1].array_params"


def test_the_specs_of_the_documentation_are_valid():
    from pathlib import Path

    docs = Path(__file__).resolve().parents[2] / "docs"
    names = sorted(p.name for p in docs.glob("*.toml"))
    assert {"ensemble-triangular.toml", "disorder-full.toml"} <= set(names)
    for name in names:
        spec = load_spec(docs / name)
        assert spec.families and all(f.kind == "perturbed-supercell" for f in spec.families)
