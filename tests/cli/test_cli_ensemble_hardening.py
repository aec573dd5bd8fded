"""``granstress ensemble`` as a hostile user runs it: outputs inside the store,
damaged files, colliding specs, runaway workers, unreachable schedulers, lost
workers, huge realisations, signals. Real subprocesses throughout."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from clitools import ENV, default_sigint, granstress_command
from ensemblespecs import SLOW, TINY, TINY_TOTAL, write

from granstress.ensembles.store import Store

G = granstress_command()


def _run(argv, timeout=120, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*G, *argv], capture_output=True, text=True, env=ENV, timeout=timeout, **kw
    )


def _one_line_error(p: subprocess.CompletedProcess, field: str, code: int = 2) -> str:
    assert p.returncode == code, (p.returncode, p.stderr)
    lines = [x for x in p.stderr.splitlines() if x.startswith("granstress: error")]
    assert len(lines) == 1 and field in lines[0], p.stderr
    assert "Traceback" not in p.stderr
    return lines[0]


@pytest.fixture(scope="module")
def store(tmp_path_factory) -> tuple[Path, Path]:
    tmp = tmp_path_factory.mktemp("hard")
    spec = write(tmp, TINY)
    st = tmp / "store"
    p = _run(["ensemble", "run", str(spec), "--store", str(st), "--workers", "1",
              "--no-progress"])  # fmt: skip
    assert p.returncode == 0, p.stderr
    return spec, st


def test_no_output_inside_a_store_and_no_empty_names(store, tmp_path):
    spec, st = store
    before = {p.name: p.read_bytes() for p in (st / "rows").iterdir()}
    rid = json.loads(_run(["ensemble", "rows", str(st), "--json"]).stdout)[0]["id"]
    for target in (st / "spec.json", st / "rows" / next(iter(before)), st / "x.json"):
        _one_line_error(_run(["ensemble", "export", str(st), rid, "-o", str(target)]), "-o")
    _one_line_error(_run(["ensemble", "summary", str(st), "--plot", str(st / "a.png")]),
                    "--plot")  # fmt: skip
    assert {p.name: p.read_bytes() for p in (st / "rows").iterdir()} == before
    assert _run(["ensemble", "status", str(st)]).returncode == 0
    _one_line_error(_run(["ensemble", "run", str(spec), "--store", ""], cwd=tmp_path), "--store")
    assert list(tmp_path.iterdir()) == []
    _one_line_error(_run(["ensemble", "summary", str(st), "--plot", ""]), "--plot")


@pytest.mark.parametrize("name", ["out.txt", "out.json", "noext"])
def test_summary_plot_refuses_unknown_formats_and_writes_exactly_there(store, tmp_path, name):
    _, st = store
    _one_line_error(_run(["ensemble", "summary", str(st), "--plot", str(tmp_path / name)]),
                    "--plot")  # fmt: skip
    assert list(tmp_path.iterdir()) == []
    p = _run(["ensemble", "summary", str(st), "--plot", str(tmp_path / "fig.svg")])
    assert p.returncode == 0, p.stderr
    assert [x.name for x in tmp_path.iterdir()] == ["fig.svg"]


def test_damaged_row_files_count_as_not_done_and_are_recomputed(store, tmp_path):
    spec, st = store
    copy = tmp_path / "copy"
    subprocess.run(["cp", "-r", str(st), str(copy)], check=True)
    rows = sorted((copy / "rows").glob("*.parquet"))
    rows[0].write_bytes(b"")  # zero bytes
    rows[1].write_bytes(rows[1].read_bytes()[:40])  # truncated
    for argv in (["status", str(copy)], ["rows", str(copy)], ["summary", str(copy)]):
        p = _run(["ensemble", *argv])
        assert p.returncode == 0, p.stderr
        assert "cannot be read" in p.stderr and "ArrowInvalid" not in p.stderr
    status = json.loads(_run(["ensemble", "status", str(copy), "--json"]).stdout)
    assert status["done"] == TINY_TOTAL - 2 and status["damaged"] == 2
    rid = json.loads(_run(["ensemble", "rows", str(st), "--json"]).stdout)[0]["id"]
    out = str(tmp_path / "a.json")
    assert _run(["ensemble", "export", str(copy), rid, "-o", out]).returncode == 0
    p = _run(["ensemble", "run", str(spec), "--store", str(copy), "--workers", "1",
              "--no-progress", "--json"])  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["computed"] == 2
    assert json.loads(_run(["ensemble", "status", str(copy), "--json"]).stdout) == {
        "total": TINY_TOTAL, "done": TINY_TOTAL, "failed": 0, "damaged": 0}  # fmt: skip


def test_another_runs_temporaries_are_left_alone(store, tmp_path):
    spec, st = store
    tmp = st / "rows" / ".abc.tmp-inflight.parquet"
    tmp.write_bytes(b"PAR1 being written")
    p = _run(["ensemble", "run", str(spec), "--store", str(st), "--no-progress"])
    assert p.returncode == 0 and tmp.exists()
    tmp.unlink()


def test_a_store_killed_while_being_created_is_resumed(tmp_path):
    spec = write(tmp_path, TINY)
    st = tmp_path / "store"
    (st / "rows").mkdir(parents=True)  # what a kill before spec.json leaves
    (st / "spec.toml").write_text(TINY)
    (st / ".spec.tmp-x1.json").write_text("{")
    p = _run(["ensemble", "run", str(spec), "--store", str(st), "--workers", "1",
              "--no-progress"])  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert Store(st).status()["done"] == TINY_TOTAL


def test_status_of_a_damaged_spec_is_one_line(store, tmp_path):
    _, st = store
    copy = tmp_path / "copy"
    subprocess.run(["cp", "-r", str(st), str(copy)], check=True)
    doc = json.loads((copy / "spec.json").read_text())
    del doc["total"]
    (copy / "spec.json").write_text(json.dumps(doc))
    _one_line_error(_run(["ensemble", "status", str(copy)]), "store")
    (copy / "spec.json").write_bytes(b"\xff\xfe not json")
    _one_line_error(_run(["ensemble", "status", str(copy)]), "store")


@pytest.mark.parametrize(
    ("entry", "field"),
    [
        ("amplitudes = [0.01, 0.0100000001]", "amplitudes[1]"),
        ("amplitudes = [0.02, 0.02]", "amplitudes[1]"),
    ],
)
def test_colliding_spec_entries_are_refused(tmp_path, entry, field):
    text = TINY.replace("amplitudes = [0.02, 0.1]", entry)
    p = _run(["ensemble", "run", str(write(tmp_path, text)), "--store", str(tmp_path / "s")])
    _one_line_error(p, field)
    assert not (tmp_path / "s").exists()


def test_huge_realisations_are_refused_before_starting(tmp_path):
    huge = "supercells = [[2, 2], [100000, 100000]]"
    text = TINY.replace("supercells = [[2, 2], [3, 3]]", huge)
    p = _run(["ensemble", "run", str(write(tmp_path, text)), "--store", str(tmp_path / "s")])
    line = _one_line_error(p, "family[0].supercells")
    assert "memory" in line and "grains" in line
    assert not (tmp_path / "s").exists()


def test_workers_are_capped_to_the_machine(tmp_path):
    spec = write(tmp_path, TINY)
    p = _run(["ensemble", "run", str(spec), "--store", str(tmp_path / "s"), "--workers", "1000",
              "--no-progress", "--json"])  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert "--workers 1000 capped to" in p.stderr
    assert json.loads(p.stdout)["workers"] <= (os.cpu_count() or 1)


def _silent_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen(1)
    return s


@pytest.mark.slow
def test_unreachable_schedulers_end_with_one_line(tmp_path):
    spec = write(tmp_path, TINY)
    silent = _silent_port()
    try:
        for addr in (f"tcp://127.0.0.1:{silent.getsockname()[1]}", "inproc://nothing"):
            t0 = time.monotonic()
            p = _run(["ensemble", "run", str(spec), "--store", str(tmp_path / "s"),
                      "--scheduler", addr, "--no-progress"], timeout=100)  # fmt: skip
            assert time.monotonic() - t0 < 60
            assert p.returncode != 0 and "Traceback" not in p.stderr
            assert len([x for x in p.stderr.splitlines() if "error" in x]) == 1, p.stderr
    finally:
        silent.close()


@pytest.mark.slow
def test_a_scheduler_without_workers_and_a_worker_killed_mid_run(tmp_path):
    spec = write(tmp_path, SLOW)
    port = _silent_port()
    addr = f"tcp://127.0.0.1:{port.getsockname()[1]}"
    port.close()
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    sched = subprocess.Popen([*dask, "--host", "127.0.0.1", "--port", addr.rsplit(":", 1)[1],
                              "--no-dashboard"], stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, start_new_session=True)  # fmt: skip
    worker = None
    try:
        time.sleep(3)
        t0 = time.monotonic()
        p = _run(["ensemble", "run", str(spec), "--store", str(tmp_path / "s"),
                  "--scheduler", addr, "--no-progress"], timeout=120)  # fmt: skip
        assert time.monotonic() - t0 < 90
        _one_line_error(p, "--scheduler", code=p.returncode)
        assert "no worker" in p.stderr
        worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", addr,
                                   "--nthreads", "1", "--nworkers", "1", "--no-nanny"],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                  start_new_session=True)  # fmt: skip
        run = subprocess.Popen([*G, "ensemble", "run", str(spec), "--store", str(tmp_path / "s"),
                                "--scheduler", addr, "--no-progress"], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, env=ENV)  # fmt: skip
        rows = tmp_path / "s" / "rows"
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and not (rows.is_dir() and any(rows.glob("*.parquet"))):
            time.sleep(0.2)
        os.killpg(worker.pid, signal.SIGKILL)
        worker.wait()
        out, err = run.communicate(timeout=120)  # the run ends
        assert run.returncode == 1 and "lost" in err, err
        assert "Traceback" not in err
    finally:
        for proc in (worker, sched):
            if proc is not None and proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()


@pytest.mark.slow
def test_sigint_during_a_run_prints_no_traceback(tmp_path):
    spec = write(tmp_path, SLOW)
    run = subprocess.Popen([*G, "ensemble", "run", str(spec), "--store", str(tmp_path / "s"),
                            "--workers", "1", "--no-progress"], stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True, env=ENV,
                           preexec_fn=default_sigint)  # fmt: skip
    rows = tmp_path / "s" / "rows"
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and not (rows.is_dir() and any(rows.glob("*.parquet"))):
        time.sleep(0.2)
    run.send_signal(signal.SIGINT)
    out, err = run.communicate(timeout=60)
    assert run.returncode != 0
    assert "Traceback" not in err and "close_clusters" not in err, err
