"""``granstress ensemble``: run (killed with SIGKILL and resumed), status, rows, export, summary."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from ensemblespecs import SLOW, TINY, TINY_TOTAL, contents, write

from granstress.cli import main
from granstress.ensembles.runner import run
from granstress.ensembles.spec import load_spec
from granstress.ensembles.store import Store
from granstress.model import generators as G
from granstress.model.io import load_array

GRANSTRESS = [sys.executable, "-m", "granstress"]


def _run(argv: list[str], **kw) -> subprocess.CompletedProcess:
    return subprocess.run([*GRANSTRESS, *argv], capture_output=True, text=True, **kw)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> tuple[Path, Path]:
    tmp = tmp_path_factory.mktemp("tiny")
    spec = write(tmp, TINY)
    store = tmp / "store"
    mp = pytest.MonkeyPatch()
    out, err = tmp / "out.txt", tmp / "err.txt"
    with out.open("w") as fo, err.open("w") as fe:
        mp.setattr(sys, "stdout", fo)
        mp.setattr(sys, "stderr", fe)
        try:
            code = main(["ensemble", "run", str(spec), "--store", str(store), "--workers", "2"])
        finally:
            mp.undo()
    assert code == 0, err.read_text()
    assert f"{TINY_TOTAL} of {TINY_TOTAL} realisations stored" in out.read_text()
    assert f"{TINY_TOTAL}/{TINY_TOTAL}" in err.read_text()  # the progress bar, on stderr
    return spec, store


def test_status_rows_export_and_summary(tiny, tmp_path, capsys):
    spec, store = tiny
    assert main(["ensemble", "status", str(store), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == {"total": TINY_TOTAL, "done": TINY_TOTAL,
                                                   "failed": 0, "damaged": 0}  # fmt: skip
    assert main(["ensemble", "rows", str(store), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == TINY_TOTAL
    for r in rows:
        for k in ("id", "class", "self_stresses", "stress_dimension", "rays", "supercell",
                  "amplitude"):  # fmt: skip
            assert k in r
        assert r["class"] == "GL" and r["stress_dimension"] == 2
        if r["rays"]:
            assert np.allclose(np.linalg.norm(r["rays"], axis=1), 1.0)
    # export: the stored realisation's array, rebuilt
    rid = "tri:3x3:a0.1:1"
    out = tmp_path / "one.json"
    assert main(["ensemble", "export", str(store), rid, "-o", str(out)]) == 0
    arr = load_array(out)
    row = next(r for r in rows if r["id"] == rid)
    want = G.disordered_supercell(G.triangular(seed=2), (3, 3), 0.1, row["seed"])
    np.testing.assert_allclose(arr.centers, want.centers, atol=1e-14)
    assert main(["analyze", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["class"] == row["class"]
    # summary, as text, JSON and a plot
    png = tmp_path / "s.png"
    assert main(["ensemble", "summary", str(store), "--json", "--plot", str(png)]) == 0
    summ = json.loads(capsys.readouterr().out)
    assert len(summ["groups"]) == 5 and png.read_bytes()[:4] == b"\x89PNG"
    assert sum(g["realisations"] for g in summ["groups"]) == TINY_TOTAL
    assert main(["ensemble", "summary", str(store)]) == 0
    assert "ray spread" in capsys.readouterr().out
    assert main(["ensemble", "summary", str(store), "--family", "honey", "--json"]) == 0
    assert {g["family"] for g in json.loads(capsys.readouterr().out)["groups"]} == {"honey"}
    assert main(["ensemble", "summary", str(store), "--family", "nope"]) == 2
    assert "--family" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "where"),
    [
        (["status", "{tmp}"], "store"),
        (["rows", "{tmp}/none", "--json"], "store"),
        (["export", "{store}", "tri:9x9:a0.1:0", "-o", "{tmp}/x.json"], "ID"),
        (["run", "{tmp}/missing.toml", "--store", "{tmp}/s"], "spec"),
        (["run", "{spec}", "--store", "{tmp}/s", "--workers", "two"], "--workers"),
    ],
)
def test_errors_are_one_line_with_exit_2(argv, where, tiny, tmp_path, capsys):
    spec, store = tiny
    argv = [a.format(tmp=tmp_path, store=store, spec=spec) for a in argv]
    assert main(["ensemble", *argv]) == 2
    cap = capsys.readouterr()
    assert cap.out == "" and cap.err.startswith(f"granstress: error: {where}:")
    assert len(cap.err.strip().splitlines()) == 1


def test_a_bad_spec_and_a_changed_spec_are_refused(tiny, tmp_path, capsys):
    spec, store = tiny
    bad = write(tmp_path, TINY.replace("realisations = 2", "realisations = -2", 1), "bad.toml")
    assert main(["ensemble", "run", str(bad), "--store", str(tmp_path / "s")]) == 2
    cap = capsys.readouterr()
    assert cap.out == "" and not (tmp_path / "s").exists()
    assert cap.err.strip() == (
        "granstress: error: family[0].realisations: input should be greater than or equal "
        "to 1, got -2"
    )
    changed = write(tmp_path, TINY.replace("seed = 5", "seed = 6"), "changed.toml")
    before = contents(store)
    assert main(["ensemble", "run", str(changed), "--store", str(store)]) == 2
    cap = capsys.readouterr()
    assert cap.out == "" and len(cap.err.strip().splitlines()) == 1
    assert "different spec" in cap.err and "seed was 5, now 6" in cap.err
    assert contents(store) == before


def test_resume_after_sigkill_stores_what_a_clean_run_stores(tmp_path):
    spec = write(tmp_path, SLOW)
    killed = tmp_path / "killed"
    proc = subprocess.Popen(
        [*GRANSTRESS, "ensemble", "run", str(spec), "--store", str(killed), "--workers", "1"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # its own process group: the cluster's workers die with it
    )
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if len(list((killed / "rows").glob("[!.]*.parquet"))) >= 2:
                break
            time.sleep(0.02)
        assert proc.poll() is None, "the run ended before it could be killed"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    part = Store(killed).status()
    assert 2 <= part["done"] < part["total"] == 12
    done = _run(["ensemble", "run", str(spec), "--store", str(killed), "--workers", "2"])
    assert done.returncode == 0, done.stderr
    assert f"12 of 12 realisations stored ({12 - part['done']} now" in done.stdout
    clean = tmp_path / "clean"
    assert run(load_spec(spec), clean, workers=1, progress=False).computed == 12
    assert contents(killed) == contents(clean)
    assert not list((killed / "rows").glob(".tmp-*"))
