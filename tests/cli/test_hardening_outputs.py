"""Output paths and streams: files exactly at the path given or refused, closed and full
standard output (real processes), lone surrogates in descriptions."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest
from clitools import ENV, granstress_command
from slabcases import triangular

from granstress.cli import main
from granstress.cli.output import Outputs, check_output_path, safe_text, write_stdout
from granstress.core.errors import InputError
from granstress.model.io import dumps_array


def _one_line_error(err: str, start: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(start), err
    assert "Traceback" not in err


@pytest.mark.parametrize(
    ("plot", "message"),
    [
        ("net.xyz", "plot: unsupported suffix '.xyz' (supported: .png, .pdf, .svg)"),
        ("outfile", "plot: 'outfile' has no suffix"),
        ("/dev/full", "plot: '/dev/full' has no suffix"),
        ("/dev/full.png", "plot: cannot write under /dev"),
        ("", "plot: the file name must not be empty"),
        ("/proc/net.png", "plot: cannot write under /proc"),
        ("FILE/net.png", "is a file, not a folder"),
        ("MISSING/net.png", "does not exist"),
        ("DIR", "is a folder, not a file name"),
    ],
)
@pytest.mark.parametrize("command", ["respond", "modes"])
def test_plot_paths_are_written_exactly_or_refused(
    capsys, tmp_path, tri_file, monkeypatch, command, plot, message
):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "DIR").mkdir()
    plot = plot.replace("FILE", str(tri_file)).replace("MISSING", str(tmp_path / "no"))
    before = sorted(p.name for p in tmp_path.iterdir())
    size = ["--width", "10", "--depth", "4"] if command == "respond" else []
    assert main([command, str(tri_file), *size, "--plot", plot]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    _one_line_error(err, "granstress: error: ")
    assert message in err
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert not Path("/dev/full.png").exists()


@pytest.mark.parametrize("suffix", [".png", ".svg", ".pdf"])
def test_the_figure_is_written_at_exactly_the_path_given(capsys, tmp_path, tri_file, suffix):
    target = tmp_path / f"net{suffix}"
    assert (
        main(["respond", str(tri_file), "--width", "10", "--depth", "4", "--plot", str(target)])
        == 0
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["net" + suffix, "tri.json"]
    head = target.read_bytes()[:5]
    assert head == {".png": b"\x89PNG\r", ".svg": b"<?xml", ".pdf": b"%PDF-"}[suffix]
    mode = target.stat().st_mode & 0o777
    assert mode == 0o666 & ~_umask()  # as any file the user creates, not 0600


def _umask() -> int:
    m = os.umask(0o022)
    os.umask(m)
    return m


def test_output_path_checks_directly(tmp_path):
    assert check_output_path(tmp_path / "a.PNG", "plot", (".png",)) == tmp_path / "a.PNG"
    for bad in ("", "   ", "a\0.png"):
        with pytest.raises(InputError):
            check_output_path(bad, "plot", (".png",))


def test_staged_files_vanish_when_the_command_fails(tmp_path):
    target = tmp_path / "a.png"
    with pytest.raises(RuntimeError), Outputs() as out:
        out.stage(target, lambda p: p.write_bytes(b"data"))
        assert len(list(tmp_path.iterdir())) == 1  # the hidden temporary only
        raise RuntimeError
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ streams (real processes)
def _run(argv: list[str], cwd: Path, stdout, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*granstress_command(), *argv], cwd=cwd, stdout=stdout, stderr=subprocess.PIPE,
        env=ENV, timeout=120, **kw,
    )  # fmt: skip


def test_full_stdout_is_one_line_exit_1_and_leaves_no_figure(tmp_path, tri_file):
    png = tmp_path / "net.png"
    argv = ["respond", str(tri_file), "--width", "10", "--depth", "4", "--plot", str(png)]
    with open("/dev/full", "w") as full:
        r = _run(argv, tmp_path, full)
    err = r.stderr.decode()
    assert r.returncode == 1, err
    assert "granstress: error: cannot write to standard output: No space left on device" in err
    assert "Traceback" not in err and "Exception ignored" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tri.json"]


def test_closed_stdout_is_one_line_exit_1_and_leaves_no_figure(tmp_path, tri_file):
    png = tmp_path / "net.png"
    argv = ["modes", str(tri_file), "--plot", str(png), "--json"]
    r = subprocess.run(
        " ".join([*granstress_command(), *argv]) + " >&-", shell=True, cwd=tmp_path,
        stderr=subprocess.PIPE, env=ENV, timeout=120,
    )  # fmt: skip
    err = r.stderr.decode()
    assert r.returncode == 1, err
    assert err.strip() == "granstress: error: cannot write to standard output: it is closed"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tri.json"]


def test_a_reader_that_closes_the_pipe_is_one_line(tmp_path, tri_file):
    argv = ["respond", str(tri_file), "--width", "200", "--depth", "100", "--json"]
    proc = subprocess.Popen(
        [*granstress_command(), *argv], cwd=tmp_path, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, env=ENV,
    )  # fmt: skip
    proc.stdout.read(10)
    proc.stdout.close()  # the reader goes away before the output is complete
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert proc.returncode in (0, 1), err  # 0: everything fitted in the pipe's buffer
    assert "Traceback" not in err and "Exception ignored" not in err
    if proc.returncode == 1:
        assert "granstress: error: cannot write to standard output" in err


def test_write_stdout_escapes_lone_surrogates(capsys):
    write_stdout("bad \udcff byte\n")
    assert capsys.readouterr().out == "bad \\udcff byte\n"
    assert safe_text("ok é") == "ok é"


# ------------------------------------------------------------------ lone surrogates
@pytest.fixture
def surrogate_file(tmp_path) -> Path:
    doc = json.loads(dumps_array(triangular()))
    doc["description"] = "grains from \udcff file"
    path = tmp_path / "surrogate.json"
    path.write_text(json.dumps(doc))  # ASCII JSON with the escape \udcff
    return path


def test_a_lone_surrogate_in_the_description_prints_and_plots(tmp_path, surrogate_file):
    png = tmp_path / "modes.png"
    r = _run(["modes", str(surrogate_file), "--plot", str(png)], tmp_path, subprocess.PIPE)
    assert r.returncode == 0, r.stderr.decode()
    assert png.read_bytes()[:4] == b"\x89PNG"
    r = _run(["analyze", str(surrogate_file)], tmp_path, subprocess.PIPE)
    assert r.returncode == 0, r.stderr.decode()
    text = r.stdout.decode("utf-8")  # valid UTF-8: the surrogate is escaped
    assert "\\udcff" in text


def test_a_lone_surrogate_in_json_output_is_valid_json(capsys, surrogate_file):
    assert main(["modes", str(surrogate_file), "--json"]) == 0
    json.loads(capsys.readouterr().out)
