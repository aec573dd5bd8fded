"""Sizes: memory and time estimated before allocating, refused with the estimate and
the available memory, progress on slow runs, and huge numbers as one-line errors."""

from __future__ import annotations

import re
import signal
import subprocess
import time
from pathlib import Path

import pytest
from clitools import ENV, granstress_command

from granstress.cli import main
from granstress.cli.common import Progress
from granstress.core.estimates import (
    Estimate,
    available_memory,
)
from granstress.model.generators import generate
from granstress.model.io import dumps_array


@pytest.fixture
def cubic_file(tmp_path) -> Path:
    path = tmp_path / "cubic.json"
    path.write_text(dumps_array(generate("cubic", seed=1)))
    return path


def _refused(capsys, argv: list[str], field: str) -> str:
    t0 = time.perf_counter()
    assert main(argv) == 2
    assert time.perf_counter() - t0 < 30  # refused before any allocation
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"granstress: error: {field}: "), err
    return lines[0]


@pytest.mark.parametrize(
    "size",
    [
        ["--width", "1e12", "--depth", "5"],
        ["--width", "1000000", "--depth", "1000000"],
        ["--sides", "walls", "--width", "1e9", "--depth", "5"],
    ],
)
def test_respond_refuses_slabs_that_cannot_fit(capsys, tri_file, size):
    msg = _refused(capsys, ["respond", str(tri_file), *size], "width")
    assert re.search(r"needs about [\d.]+ [KMGTPE]iB and ", msg), msg
    assert re.search(r"this machine has [\d.]+ [KMGTPE]?i?B of memory available", msg), msg


def test_respond_refuses_a_3d_slab_that_cannot_fit(capsys, cubic_file):
    msg = _refused(
        capsys, ["respond", str(cubic_file), "--width", "100000", "100000", "--depth", "5"], "width"
    )
    assert "100000 x 100000 x 5 slab" in msg


def test_the_memory_limit_can_be_lowered(capsys, tri_file, monkeypatch):
    monkeypatch.setenv("GRANSTRESS_MEMORY_LIMIT", "1M")
    assert available_memory() <= 2**20
    msg = _refused(capsys, ["respond", str(tri_file), "--width", "300", "--depth", "300"], "width")
    assert "1 MiB of memory available" in msg
    monkeypatch.delenv("GRANSTRESS_MEMORY_LIMIT")
    assert main(["respond", str(tri_file), "--width", "30", "--depth", "10"]) == 0


@pytest.mark.parametrize("samples", ["1e11", "100000000000"])
def test_modes_refuses_samples_that_cannot_fit(capsys, tri_file, samples):
    msg = _refused(capsys, ["modes", str(tri_file), "--samples", samples], "samples")
    assert "100000000000 wavenumbers" in msg and "memory available" in msg


@pytest.mark.parametrize("option", ["--depth", "--samples", "--layer"])
def test_a_400_digit_number_is_one_line(capsys, tri_file, option):
    big = "9" * 400
    value = [big, "1"] if option == "--layer" else [big]
    msg = _refused(capsys, ["modes", str(tri_file), option, *value], option.lstrip("-"))
    assert "must be at most" in msg and "400-digit number" in msg
    msg = _refused(capsys, ["respond", str(tri_file), "--width", "4", "--depth", big], "depth")


class _Plain:
    """Standard error that is not a terminal (pytest's capture, looked up when written)."""

    def isatty(self) -> bool:
        return False

    def write(self, text: str) -> int:
        import sys

        return sys.stderr.write(text)

    def flush(self) -> None:
        import sys

        sys.stderr.flush()


def test_heartbeat_lines_for_a_slow_sampling(capsys):
    est = Estimate("1000000 wavenumbers", 1e6, 1e4)
    with Progress("modes", est, stage="sampling", lead="sampling ", stream=_Plain(), every=0.05):
        time.sleep(0.3)
    err = capsys.readouterr().err.splitlines()
    assert (
        err[0]
        == "granstress modes: sampling 1000000 wavenumbers: about 977 KiB and 2.8 h estimated"
    )
    assert len(err) >= 3 and all(ln.startswith("granstress modes: sampling (") for ln in err[1:])
    quick = Estimate("3 wavenumbers", 1.0, 0.01)
    with Progress("modes", quick, stage="sampling", stream=_Plain(), every=0.05):
        time.sleep(0.1)
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize(
    ("argv", "first"),
    [
        (["modes", "FILE", "--samples", "1e6"], "granstress modes: sampling 1000000 wavenumbers"),
        (
            ["respond", "FILE", "--width", "100000", "--depth", "100000", "--stream"],
            "granstress respond: a 100000 x 100000 slab (3e+10 unknowns):",
        ),
    ],
)
def test_slow_runs_say_so_at_once_and_stop_on_sigterm(tmp_path, tri_file, argv, first):
    argv = [str(tri_file) if a == "FILE" else a for a in argv]
    proc = subprocess.Popen(
        [*granstress_command(), *argv], cwd=tmp_path, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, env=ENV,
    )  # fmt: skip
    line = proc.stderr.readline().decode()
    assert line.startswith(first) and "estimated" in line, line
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=30)  # within the watchdog's grace, not minutes
    assert proc.returncode == 143, err
    assert err.decode().strip().splitlines()[-1] == "granstress: terminated"
    assert out == b"" and sorted(p.name for p in tmp_path.iterdir()) == ["tri.json"]


def test_respond_progress_can_be_turned_off(capsys, tri_file, monkeypatch):
    monkeypatch.setattr("granstress.core.estimates.PROGRESS_AFTER", 0.0)
    assert main(["respond", str(tri_file), "--width", "20", "--depth", "8", "--json"]) == 0
    err = capsys.readouterr().err
    assert "granstress respond: a 20 x 8 slab (480 unknowns):" in err and "estimated" in err
    args = ["respond", str(tri_file), "--width", "20", "--depth", "8", "--json", "--no-progress"]
    assert main(args) == 0
    assert "granstress respond:" not in capsys.readouterr().err
