"""granstress.ensembles.realisation and store: deterministic rows, atomic Parquet files."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest
from ensemblespecs import TINY, TINY_TOTAL, contents

from granstress.core.errors import InputError
from granstress.ensembles import realisation as R
from granstress.ensembles.spec import parse_spec
from granstress.ensembles.store import SCHEMA, STALE_SECONDS, TIMING_COLUMNS, Store
from granstress.model import generators as G


@pytest.fixture(scope="module")
def spec():
    return parse_spec(TINY)


def test_realisations_ids_and_seeds_are_stable(spec):
    rs = R.realisations(spec)
    assert len(rs) == TINY_TOTAL and len({r.id for r in rs}) == TINY_TOTAL
    assert rs[0].id == "tri:2x2:a0.02:0" and rs[-1].id == "honey:2x2:a0.05:1"
    assert len({r.seed for r in rs}) == TINY_TOTAL
    # a seed depends on (family seed, family, parameters, index) only: the same in a
    # fresh interpreter (no Python hash), and different when any of them changes
    code = (
        "from granstress.ensembles.realisation import realisation_seed as s;"
        "print(s(1, 'tri', {'supercell': [2, 2], 'amplitude': 0.02}, 0))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert int(out.stdout) == rs[0].seed
    base = R.realisation_seed(1, "tri", {"supercell": [2, 2], "amplitude": 0.02}, 0)
    for other in (
        R.realisation_seed(2, "tri", {"supercell": [2, 2], "amplitude": 0.02}, 0),
        R.realisation_seed(1, "tri2", {"supercell": [2, 2], "amplitude": 0.02}, 0),
        R.realisation_seed(1, "tri", {"supercell": [2, 3], "amplitude": 0.02}, 0),
        R.realisation_seed(1, "tri", {"supercell": [2, 2], "amplitude": 0.02}, 1),
    ):
        assert other != base
    # adding a family does not change the seeds of the others
    tri_family = "[[family]]" + TINY.split("[[family]]")[1]
    more = parse_spec(TINY + tri_family.replace('name = "tri"', 'name = "tri2"'))
    assert [f.name for f in more.families] == ["tri", "honey", "tri2"]
    assert [r.seed for r in R.realisations(more)][:TINY_TOTAL] == [r.seed for r in rs]


def test_a_row_is_the_analysis_of_the_disordered_supercell(spec):
    task = R.tasks(spec)[5]
    r = task.realisation
    row = R.compute(task)
    arr = G.disordered_supercell(G.triangular(seed=2), r.params["supercell"],
                                 r.params["amplitude"], r.seed)  # fmt: skip
    assert row["error"] is None and row["grains"] == arr.n_grains == 9
    assert row["class"] == "GL" and row["stress_dimension"] == 2
    assert row["unknowns"] == row["equations"] == 27
    rays = np.array(row["rays"])
    np.testing.assert_allclose(np.linalg.norm(rays, axis=1), 1.0)
    ang = np.degrees(np.arctan2(rays[:, 1], rays[:, 0])) % 180
    np.testing.assert_allclose(ang, row["ray_angles_deg"], atol=1e-9)
    N = np.array(row["N"]).reshape(-1, 2, 2)
    assert N.shape == (1, 2, 2) and np.allclose(N[0], N[0].T)
    untimed = {k: 0 for k in TIMING_COLUMNS}
    assert R.compute(task) | untimed == row | untimed


def test_a_failing_realisation_is_a_row_with_its_error(spec):
    task = R.tasks(spec)[0]
    bad = R.Task(task.realisation, task.family.model_copy(update={"array": "nowhere"}))
    row = R.compute(bad)
    assert row["error"].startswith("InputError") and "\n" not in row["error"]
    assert "class" not in row and row["id"] == task.realisation.id


def test_store_round_trip_and_resume_bookkeeping(tmp_path, spec):
    st = Store(tmp_path / "s")
    st.open(spec, TINY_TOTAL, TINY)
    assert (tmp_path / "s" / "spec.toml").read_text() == TINY
    assert st.status() == {"total": TINY_TOTAL, "done": 0, "failed": 0, "damaged": 0}
    rows = [R.compute(t) for t in R.tasks(spec)[:3]]
    rows[2] = {**rows[2], "error": "RuntimeError: boom", "class": None}
    for row in rows:
        st.write(row)
    # a writer killed mid-file leaves only a temporary file: ignored, then cleaned
    (st.rows_dir / ".tmp-abc.parquet").write_bytes(b"PAR1 half a file")
    assert st.done_ids() == {r["id"] for r in rows}
    assert st.status() == {"total": TINY_TOTAL, "done": 3, "failed": 1, "damaged": 0}
    back = Store(tmp_path / "s").rows()
    assert [b["id"] for b in back] == sorted(r["id"] for r in rows)
    by = {b["id"]: b for b in back}
    for r in rows:
        b = by[r["id"]]
        assert b["params"] == json.loads(r["params"])
        for k in SCHEMA.names:
            if k != "params":
                assert b[k] == r.get(k), k
    # a fresh temporary may be another run's write in flight: kept; a stale one goes
    tmp = st.rows_dir / ".tmp-abc.parquet"
    assert st._clean() == 0 and tmp.exists()
    old = time.time() - 2 * STALE_SECONDS
    os.utime(tmp, (old, old))
    assert st._clean() == 1 and not tmp.exists()
    assert contents(st) == contents(tmp_path / "s")


def test_a_store_refuses_another_spec(tmp_path, spec):
    st = Store(tmp_path / "s")
    st.open(spec, TINY_TOTAL)
    st.open(parse_spec(TINY), TINY_TOTAL)  # the same spec again: fine
    other = parse_spec(TINY.replace("amplitudes = [0.02, 0.1]", "amplitudes = [0.02, 0.2]"))
    with pytest.raises(InputError) as exc:
        st.open(other, TINY_TOTAL)
    msg = str(exc.value)
    assert exc.value.field == "store" and "different spec" in msg and "amplitudes" in msg
    assert len(msg.splitlines()) == 1
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "file.txt").write_text("x")
    with pytest.raises(InputError, match="not an ensemble store"):
        Store(tmp_path / "busy").open(spec, TINY_TOTAL)
    with pytest.raises(InputError, match="not an ensemble store"):
        Store(tmp_path / "nothing").status()


def test_export_rebuilds_the_same_array(tmp_path, spec):
    st = Store(tmp_path / "s")
    st.open(spec, TINY_TOTAL)
    task = R.find(st.spec(), "honey:2x2:a0.05:1")
    arr = R.build(task)
    want = G.disordered_supercell(G.honeycomb(c=(0.06, -0.04), seed=3), (2, 2), 0.05,
                                  task.realisation.seed)  # fmt: skip
    np.testing.assert_array_equal(arr.centers, want.centers)
    with pytest.raises(InputError) as exc:
        R.find(st.spec(), "honey:2x2:a0.05:7")
    assert exc.value.field == "ID"


def test_jammed_realisations_are_deterministic_packings():
    spec = parse_spec(
        '[[family]]\nname = "jam"\nkind = "jammed"\ndimension = 2\ngrains = [24]\n'
        "pressures = [0.01]\nrealisations = 2\nseed = 7\n"
    )
    t0, t1 = R.tasks(spec)
    assert t0.realisation.id == "jam:N24:p0.01:0"
    a, b = R.build(t0), R.build(t0)
    np.testing.assert_array_equal(a.centers, b.centers)
    assert not np.array_equal(R.build(t1).centers, a.centers)
    row = R.compute(t0)
    # frictionless spheres jammed at p > 0 have z > 2d: hyperstatic, every stress supported
    assert row["error"] is None and row["class"] == "hyperstatic"
    assert row["stress_dimension"] == 3 and row["rays"] == []


def test_a_file_array_travels_with_the_store(tmp_path):
    from ensemblespecs import write

    from granstress.ensembles.spec import load_spec
    from granstress.model.io import dumps_array

    (tmp_path / "hc.json").write_text(dumps_array(G.honeycomb(c=(0.1, 0.05), seed=4)))
    text = TINY.replace('array = "honeycomb"', 'array = "hc.json"').replace(
        "array_params = { c = [0.06, -0.04], seed = 3 }\n", ""
    )
    spec = load_spec(write(tmp_path, text))
    st = Store(tmp_path / "s")
    st.open(spec, TINY_TOTAL)
    (tmp_path / "hc.json").unlink()  # the store and the tasks carry the array itself
    task = R.find(st.spec(), "honey:2x2:a0.05:0")
    assert task.base is not None
    arr = R.build(task)
    want = G.disordered_supercell(G.honeycomb(c=(0.1, 0.05), seed=4), (2, 2), 0.05,
                                  task.realisation.seed)  # fmt: skip
    np.testing.assert_allclose(arr.centers, want.centers, atol=1e-14)
    assert st.spec().digest() == spec.digest()
