"""granstress.ensembles.runner on Dask: determinism across worker counts, resume, clusters."""

from __future__ import annotations

import shutil

import pytest
from distributed import LocalCluster
from ensemblespecs import TINY, TINY_TOTAL, contents

from granstress.ensembles.runner import run
from granstress.ensembles.spec import parse_spec
from granstress.ensembles.store import Store


@pytest.fixture(scope="module")
def spec():
    return parse_spec(TINY)


@pytest.fixture(scope="module")
def one_worker(tmp_path_factory, spec):
    path = tmp_path_factory.mktemp("one") / "store"
    res = run(spec, path, workers=1, progress=False)
    assert (res.total, res.computed, res.skipped, res.lost) == (TINY_TOTAL, TINY_TOTAL, 0, 0)
    return path


def test_one_and_two_workers_store_the_same_rows(tmp_path, spec, one_worker):
    # two workers on a store that already holds half of the realisations (those of the
    # 1-worker run: a resumed run); the other half is computed by the two workers
    st = Store(tmp_path / "two")
    st.open(spec, TINY_TOTAL)
    files = sorted((one_worker / "rows").glob("[!.]*.parquet"))
    for f in files[::2]:
        shutil.copy(f, st.rows_dir / f.name)
    res = run(spec, st, workers=2, progress=False)
    assert (res.skipped, res.computed, res.workers) == (TINY_TOTAL // 2, TINY_TOTAL // 2, 2)
    a, b = contents(one_worker), contents(st)
    assert len(a) == TINY_TOTAL and a == b
    assert {r["class"] for r in a} == {"GL"}
    # nothing left to do: no cluster is started
    again = run(spec, st, workers=2, progress=False)
    assert (again.computed, again.skipped, again.workers) == (0, TINY_TOTAL, 0)


def test_a_separately_started_scheduler(tmp_path, spec, one_worker):
    with LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        dashboard_address=None,
        scheduler_kwargs={"dashboard_address": ":0"},
    ) as cluster:
        res = run(spec, tmp_path / "remote", scheduler=cluster.scheduler_address, progress=False)
    assert (res.computed, res.workers) == (TINY_TOTAL, 1)
    assert contents(tmp_path / "remote") == contents(one_worker)


def test_workers_and_scheduler_are_exclusive(tmp_path, spec):
    from granstress.core.errors import InputError

    with pytest.raises(InputError) as exc:
        run(spec, tmp_path / "x", workers=2, scheduler="tcp://127.0.0.1:9", progress=False)
    assert exc.value.field == "--workers"
    with pytest.raises(InputError):
        run(spec, tmp_path / "x", workers=0, progress=False)
