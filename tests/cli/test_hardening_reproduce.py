"""``granstress reproduce --out DIR`` never loses data: unsafe paths, a folder that
appears during the run, and signals (real processes, real signals)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from clitools import default_sigint, granstress_command

import granstress.report.runner as runner
import granstress.report.sections as registry
from granstress.cli import main
from granstress.report.core import Check, Section, SectionSpec, Settings

ENV = {**os.environ, "PYTHONWARNINGS": "", "COLUMNS": "100"}


def _ok(sec: Section, st: Settings) -> None:
    sec.add(Check("fine", 0.0, 0.0))


def _spec(compute) -> SectionSpec:
    return SectionSpec("probe", "Probe", "The paper says so.", compute)


def _tree(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
    }


# ------------------------------------------------------------------ unsafe paths
@pytest.mark.parametrize("out", ["", " ", ".", "./", "CWD", "PARENT", "/", "HOME", "~"])
def test_paths_that_must_never_be_replaced_are_refused(tmp_path, monkeypatch, capsys, out):
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    (tmp_path / "home").mkdir()
    monkeypatch.setattr(registry, "SECTIONS", (_spec(_ok),))
    value = {
        "CWD": str(work),
        "PARENT": str(tmp_path),
        "HOME": str(tmp_path / "home"),
    }.get(out, out)
    before = sorted(os.listdir(tmp_path)), sorted(os.listdir(work))
    assert main(["reproduce", "--out", value, "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("granstress: error: --out: "), err
    assert (sorted(os.listdir(tmp_path)), sorted(os.listdir(work))) == before
    assert work.is_dir() and Path.cwd() == work


def test_parent_that_is_a_file_and_special_file_systems_are_refused(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("keep")
    for out in (str(f / "rep"), str(f / "a" / "b"), "/proc/granstress-report", "/sys/x"):
        assert main(["reproduce", "--out", out, "--no-progress"]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("granstress: error: --out: ") and "\n" not in err, err
    assert f.read_text() == "keep"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_a_folder_with_user_files_beside_a_report_is_not_ours(tmp_path, monkeypatch):
    monkeypatch.setattr(registry, "SECTIONS", (_spec(_ok),))
    out = tmp_path / "rep"
    assert main(["reproduce", "--out", str(out), "--no-progress"]) == 0
    (out / "my-notes.txt").write_text("mine")
    before = _tree(out)
    assert main(["reproduce", "--out", str(out), "--no-progress", "--seed", "5"]) == 2
    assert _tree(out) == before


def test_an_empty_folder_is_filled_and_kept(tmp_path, monkeypatch):
    monkeypatch.setattr(registry, "SECTIONS", (_spec(_ok),))
    out = tmp_path / "rep"
    out.mkdir()
    ino = out.stat().st_ino
    assert main(["reproduce", "--out", str(out), "--no-progress"]) == 0
    assert out.stat().st_ino == ino  # the user's folder itself, not a new one
    assert (out / "results.json").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


# ------------------------------------------------------------------ appearing folder
def test_a_folder_appearing_during_the_report_is_never_replaced(tmp_path, monkeypatch, capsys):
    out = tmp_path / "rep"

    def intruder(sec: Section, st: Settings) -> None:
        # another program creates the destination while the report is being made
        out.mkdir()
        (out / "theirs.txt").write_text("precious")
        _ok(sec, st)

    monkeypatch.setattr(registry, "SECTIONS", (_spec(intruder),))
    assert main(["reproduce", "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("granstress: error: --out: ") and "not written" in err[-1]
    assert _tree(out) == {"theirs.txt": b"precious"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


def test_a_folder_appearing_just_before_the_move_is_never_replaced(tmp_path, monkeypatch):
    """The destination is a previous report at the start; just before the final move
    another run replaces it by a folder of someone else."""
    monkeypatch.setattr(registry, "SECTIONS", (_spec(_ok),))
    out = tmp_path / "rep"
    assert main(["reproduce", "--out", str(out), "--no-progress"]) == 0
    real_move = runner._move_into_place

    def swap_then_move(tmp: Path, dest: Path) -> None:
        runner._remove_report(dest)
        dest.mkdir()
        (dest / "theirs.txt").write_text("precious")
        real_move(tmp, dest)

    monkeypatch.setattr(runner, "_move_into_place", swap_then_move)
    assert main(["reproduce", "--out", str(out), "--no-progress"]) == 2
    assert _tree(out) == {"theirs.txt": b"precious"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


def test_a_report_swapped_between_check_and_rename_is_put_back(tmp_path, monkeypatch):
    """The moved-aside folder is checked again: if it is not a report of ours it goes
    back where it was."""
    monkeypatch.setattr(registry, "SECTIONS", (_spec(_ok),))
    out = tmp_path / "rep"
    assert main(["reproduce", "--out", str(out), "--no-progress"]) == 0
    real_check = runner.not_a_report
    calls = []

    def check(folder: Path) -> str | None:
        calls.append(folder)
        if len(calls) == 2:  # the moment of the move: someone adds a file
            (folder / "theirs.txt").write_text("precious")
        return real_check(folder)

    monkeypatch.setattr(runner, "not_a_report", check)
    assert main(["reproduce", "--out", str(out), "--no-progress", "--seed", "3"]) == 2
    assert (out / "theirs.txt").read_text() == "precious"
    assert json.loads((out / "results.json").read_text())["seed"] == 2024
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


def test_a_full_disk_is_an_environment_failure(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(registry, "SECTIONS", (_spec(_ok),))

    def full(folder, sections, info):
        (folder / "report.md").write_text("half")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(runner, "write_report", full)
    out = tmp_path / "a" / "rep"
    assert main(["reproduce", "--out", str(out), "--no-progress"]) == 1
    err = capsys.readouterr().err.strip()
    why = "No space left on device"
    assert err == f"granstress: error: --out: cannot write the report beside {out}: {why}"
    assert list(tmp_path.iterdir()) == []  # neither the report nor the folder it made


# ------------------------------------------------------------------ real signals
def _spawn(out: Path, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [*granstress_command(), "reproduce", "--quick", "--out", str(out)],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=ENV,
        preexec_fn=default_sigint,
    )


def _wait_for_tmp(folder: Path, proc: subprocess.Popen, name: str) -> None:
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if any(p.name.startswith(f".{name}.tmp-") for p in folder.iterdir()):
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.02)
    raise AssertionError("no temporary folder appeared")


@pytest.mark.parametrize(
    ("sig", "code", "word"),
    [(signal.SIGTERM, 143, "terminated"), (signal.SIGHUP, 129, "terminated"),
     (signal.SIGINT, 130, "interrupted")],
)  # fmt: skip
def test_a_signal_during_the_report_removes_the_temporary_folder(tmp_path, sig, code, word):
    out = tmp_path / "rep"
    proc = _spawn(out, tmp_path)
    _wait_for_tmp(tmp_path, proc, "rep")
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    text = err.decode()
    assert proc.returncode == code, text
    assert text.strip().splitlines()[-1] == f"granstress: {word}"
    assert "Traceback" not in text
    assert list(tmp_path.iterdir()) == []


def test_a_signal_keeps_a_previous_report(tmp_path, monkeypatch):
    monkeypatch.setattr(registry, "SECTIONS", (_spec(_ok),))
    out = tmp_path / "rep"
    assert main(["reproduce", "--out", str(out), "--no-progress"]) == 0
    before = _tree(out)
    proc = _spawn(out, tmp_path)
    _wait_for_tmp(tmp_path, proc, "rep")
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=60)
    assert proc.returncode == 143
    assert _tree(out) == before
    assert [p.name for p in tmp_path.iterdir()] == ["rep"]


def _wait_for_sigint_handler(proc: subprocess.Popen) -> None:
    """Wait until the child catches SIGINT (``SigCgt`` of ``/proc/PID/status``): before
    that the interpreter is not initialised and a SIGINT kills it outright, whatever
    the program does (on a loaded machine that takes more than the delays below)."""
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            with open(f"/proc/{proc.pid}/status") as fh:
                caught = next(ln for ln in fh if ln.startswith("SigCgt:"))
        except (OSError, StopIteration):
            caught = "SigCgt: 0"
        if int(caught.split()[1], 16) & (1 << (signal.SIGINT - 1)):
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.005)
    raise AssertionError("the child never caught SIGINT")


@pytest.mark.parametrize("delay", [0.3, 0.8])
def test_sigint_during_start_up_is_one_line_and_130(tmp_path, delay):
    out = tmp_path / "rep"
    proc = _spawn(out, tmp_path)
    _wait_for_sigint_handler(proc)  # the interpreter is up (not a kill before Python runs)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    text = err.decode()
    assert proc.returncode == 130, text
    assert text.strip().splitlines()[-1] == "granstress: interrupted"
    assert "Traceback" not in text and "KeyboardInterrupt" not in text
    assert list(tmp_path.iterdir()) == []


def test_sigint_during_the_heavy_imports_is_one_line_and_130(tmp_path):
    """Deterministic: the signal arrives once the entry point is loaded and while the
    numerical modules are being imported (what ``granstress reproduce`` does first)."""
    code = (
        "import sys, time; sys.argv[0] = 'granstress'\n"
        "import granstress.cli\n"
        "assert 'numpy' not in sys.modules\n"
        "print('ready', flush=True); time.sleep(0.5)\n"
        "import granstress.report.runner\n"
        "time.sleep(30)\n"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", code], cwd=tmp_path, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, env=ENV, preexec_fn=default_sigint,
    )  # fmt: skip
    assert proc.stdout.readline().strip() == b"ready"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert err.decode().strip() == "granstress: interrupted"
