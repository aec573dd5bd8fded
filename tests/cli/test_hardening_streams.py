"""Outputs of import, export and lattice never destroy an input or a device node; a failed
standard output leaves no file; signals just after the output are one line (real
processes, real read-only files, /dev/full, closed streams and signals)."""

from __future__ import annotations

import errno
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
from clitools import ENV, default_sigint, granstress_command

from granstress.cli import main
from granstress.core import atomic

#: A 4 x 4 square packing of touching disks (radius 0.5 in a 4 x 4 box): a plain table.
TABLE = "".join(f"{i + 0.5} {j + 0.5} 0.5\n" for i in range(4) for j in range(4))
IMPORT = ["--format", "table", "--box", "4", "4", "--gap", "0.01"]


@pytest.fixture
def table(tmp_path) -> Path:
    path = tmp_path / "sq.txt"
    path.write_text(TABLE)
    return path


@pytest.fixture
def disks(tmp_path) -> Path:
    """An array with radii (export lammps-data needs them): the imported table."""
    path = tmp_path / "disks.json"
    src = tmp_path / "disks.txt"
    src.write_text(TABLE)
    assert main(["import", str(src), *IMPORT, "-o", str(path)]) == 0
    src.unlink()
    return path


def _run(argv: list[str], cwd: Path, stdout=subprocess.PIPE, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*granstress_command(), *argv], cwd=cwd, stdout=stdout, stderr=subprocess.PIPE,
        env=ENV, timeout=120, **kw,
    )  # fmt: skip


def _shell(command: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        command, shell=True, cwd=cwd, capture_output=True, env=ENV, timeout=120,
        executable="/bin/bash",
    )  # fmt: skip


def _one_line(r: subprocess.CompletedProcess, code: int, text: str) -> None:
    err = r.stderr.decode()
    assert r.returncode == code, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("granstress: error: "), err
    assert text in lines[0], err
    assert "Traceback" not in err and "Exception ignored" not in err


def _names(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


# ------------------------------------------------------------------ inputs are never outputs
def test_import_refuses_to_write_over_its_input(tmp_path, table):
    same = tmp_path / "sq.json"
    os.link(table, same)  # the input under an output's name
    r = _run(["import", "sq.json", *IMPORT, "-o", "sq.json"], tmp_path)
    _one_line(r, 2, "-o: 'sq.json' is the input 'sq.json': refusing to overwrite an input")
    r = _run(["import", "sq.txt", *IMPORT, "-o", "sq.json"], tmp_path)  # a hard link
    _one_line(r, 2, "refusing to overwrite an input")
    assert table.read_text() == TABLE and same.read_text() == TABLE
    assert _names(tmp_path) == ["sq.json", "sq.txt"]


def test_export_refuses_to_write_over_its_input(tmp_path, disks):
    before = disks.read_bytes()
    r = _run(["export", str(disks), "-o", str(disks)], tmp_path)
    _one_line(r, 2, "-o: unsupported suffix '.json'")
    (tmp_path / "net.vtu").symlink_to(disks.name)  # the input under a VTK name
    r = _run(["export", str(disks), "-o", "net.vtu"], tmp_path)
    _one_line(r, 2, "refusing to overwrite an input")
    assert disks.read_bytes() == before and (tmp_path / "net.vtu").is_symlink()


# ------------------------------------------------------------------ read-only files, devices
def test_a_read_only_output_is_refused_and_kept(tmp_path, table, disks):
    ro = tmp_path / "ro.json"
    ro.write_text("keep")
    ro.chmod(0o444)
    r = _run(["import", str(table), *IMPORT, "-o", str(ro)], tmp_path)
    _one_line(r, 2, f"-o: {str(ro)!r} is read-only: not replaced")
    rod = tmp_path / "ro.data"
    rod.write_text("keep")
    rod.chmod(0o444)
    r = _run(["export", str(disks), "-o", str(rod)], tmp_path)
    _one_line(r, 2, "is read-only: not replaced")
    for f in (ro, rod):
        assert f.read_text() == "keep" and stat.S_IMODE(f.stat().st_mode) == 0o444
    assert not [n for n in _names(tmp_path) if ".tmp-" in n]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["import", "TABLE", *IMPORT, "-o", "/dev/full"],
         "-o: cannot write '/dev/full': No space left on device"),
        (["export", "DISKS", "--format", "vtk", "-o", "/dev/full"],
         "-o: '/dev/full' has no suffix"),
        (["export", "DISKS", "-o", "/dev/full.data"], "-o: cannot write under /dev"),
    ],
)  # fmt: skip
def test_dev_full_is_one_line_exit_2_and_stays_a_device(tmp_path, table, disks, argv, message):
    argv = [{"TABLE": str(table), "DISKS": str(disks)}.get(a, a) for a in argv]
    before = os.stat("/dev/full")
    assert stat.S_ISCHR(before.st_mode)
    r = _run(argv, tmp_path)
    _one_line(r, 2, message)
    after = os.stat("/dev/full")
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev
    assert after.st_ino == before.st_ino


def test_dev_null_and_dev_stdout_are_written_straight_through(tmp_path, table):
    r = _run(["import", str(table), *IMPORT, "-o", "/dev/null"], tmp_path)
    assert r.returncode == 0 and b"written to /dev/null" in r.stdout
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    r = _run(["import", str(table), *IMPORT, "-o", "/dev/stdout", "--json"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert b'"description": "imported from sq.txt (table)"' in r.stdout
    assert b'"grains": 16' in r.stdout


def test_a_fifo_or_a_folder_is_refused(tmp_path, table):
    os.mkfifo(tmp_path / "pipe.json")
    r = _run(["import", str(table), *IMPORT, "-o", "pipe.json"], tmp_path)
    _one_line(r, 2, "is a FIFO (named pipe), not a file to write")
    (tmp_path / "dir.json").mkdir()
    r = _run(["import", str(table), *IMPORT, "-o", "dir.json"], tmp_path)
    _one_line(r, 2, "is a folder")


# ------------------------------------------------------------------ standard output fails
@pytest.mark.parametrize(
    ("redirect", "why"),
    [("> /dev/full", "No space left on device"), (">&-", "it is closed")],
)
def test_a_failed_json_print_removes_the_output(tmp_path, table, redirect, why):
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)
    cmd = " ".join([*granstress_command(), "import", str(table), *IMPORT, "-o", "out.json",
                    "--json"]) + " " + redirect  # fmt: skip
    r = _shell(cmd, tmp_path)
    _one_line(r, 1, f"cannot write to standard output: {why}")
    assert _names(tmp_path) == ["sq.txt"]


def test_a_reader_that_goes_away_leaves_no_output(tmp_path, table):
    proc = subprocess.Popen(
        [*granstress_command(), "import", str(table), *IMPORT, "-o", "out.json", "--json"],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=ENV,
    )  # fmt: skip
    proc.stdout.close()  # before anything was printed
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert proc.returncode == 1, err
    why = "the reader closed the pipe"
    assert err.strip() == f"granstress: error: cannot write to standard output: {why}"
    assert _names(tmp_path) == ["sq.txt"]


@pytest.mark.parametrize(
    "argv",
    [
        ["lattice", "triangular"],
        ["lattice", "--list"],
        ["import", "TABLE", *IMPORT, "--json"],
        ["export", "DISKS", "-o", "x.vtu"],
        ["modes", "TRI"],
    ],
)
def test_closed_standard_output_is_one_line_never_an_attribute_error(
    tmp_path, table, disks, tri_file, argv
):
    argv = [{"TABLE": str(table), "DISKS": str(disks), "TRI": str(tri_file)}.get(a, a)
            for a in argv]  # fmt: skip
    before = _names(tmp_path)
    r = _shell(" ".join([*granstress_command(), *argv]) + " >&-", tmp_path)
    _one_line(r, 1, "cannot write to standard output: it is closed")
    assert b"AttributeError" not in r.stderr
    assert _names(tmp_path) == before


@pytest.mark.parametrize("unbuffered", ["1", ""])
def test_a_pipe_closed_early_is_the_broken_pipe_error_never_a_silent_0(tmp_path, unbuffered):
    cmd = (
        f"PYTHONUNBUFFERED={unbuffered} "
        + " ".join([*granstress_command(), "lattice", "triangular", "--supercell", "60", "60"])
        + ' | head -c 10; echo " rc=${PIPESTATUS[0]}"'
    )
    r = _shell(cmd, tmp_path)
    assert r.stdout.decode().endswith(" rc=1\n"), r.stdout[-40:]
    err = r.stderr.decode()
    assert err.strip() == (
        "granstress: error: cannot write to standard output: the reader closed the pipe"
    ), err


# ------------------------------------------------------------------ failed renames
@pytest.mark.parametrize("code", [errno.EBUSY, errno.EISDIR, errno.ENOSPC])
def test_no_temporary_is_left_when_the_rename_fails(tmp_path, table, monkeypatch, capsys, code):
    def refuse(src, dst):
        raise OSError(code, os.strerror(code))

    monkeypatch.setattr(atomic.os, "replace", refuse)
    out = tmp_path / "out.json"
    assert main(["import", str(table), *IMPORT, "-o", str(out)]) == 1
    err = capsys.readouterr().err.strip()
    assert err == f"granstress: error: -o: cannot write {str(out)!r}: {os.strerror(code)}"
    assert _names(tmp_path) == ["sq.txt"]


def test_a_no_space_write_leaves_no_temporary(tmp_path, table, monkeypatch, capsys):
    import granstress.cli.importer as importer

    def full(array, path) -> None:
        with open(path, "w") as fh:
            fh.write("{")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(importer, "_write", full)
    assert main(["import", str(table), *IMPORT, "-o", str(tmp_path / "out.json")]) == 1
    assert "No space left on device" in capsys.readouterr().err
    assert _names(tmp_path) == ["sq.txt"]


# ------------------------------------------------------------------ signals after the output
def _signal_after_output(tmp_path: Path, sig: int, delay: float) -> tuple[int, str]:
    proc = subprocess.Popen(
        [*granstress_command(), "lattice", "triangular"], cwd=tmp_path,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=ENV, preexec_fn=default_sigint,
    )  # fmt: skip
    assert proc.stdout.readline().startswith(b"{")  # the output is there
    time.sleep(delay)
    proc.send_signal(sig)
    _out, err = proc.communicate(timeout=60)
    return proc.returncode, err.decode()


@pytest.mark.parametrize(
    ("sig", "code", "word"),
    [(signal.SIGTERM, 143, "terminated"), (signal.SIGINT, 130, "interrupted")],
)
def test_a_signal_just_after_the_output_is_one_line(tmp_path, sig, code, word):
    for delay in (0.0, 0.0, 0.001, 0.003, 0.01, 0.02):
        rc, err = _signal_after_output(tmp_path, sig, delay)
        assert "Traceback" not in err and "Exception ignored" not in err, err
        assert rc in (0, code), err
        if rc == code:
            assert err.strip() == f"granstress: {word}", err
        else:
            assert err == ""


@pytest.mark.parametrize(
    ("sig", "code", "word"),
    [(signal.SIGTERM, 143, "terminated"), (signal.SIGINT, 130, "interrupted")],
)
@pytest.mark.parametrize("when", ["at exit", "from a thread"])
def test_a_signal_during_shutdown_exits_with_its_code_and_one_line(tmp_path, sig, code, word, when):
    """Deterministic: the console script's process signals itself once the output was
    written, from an exit hook (during the shutdown) or from another thread."""
    hook = {
        "at exit": "atexit.register(lambda: (os.kill(os.getpid(), SIG), time.sleep(5)))",
        "from a thread": "threading.Thread(target=lambda: (time.sleep(0.5), "
        "os.kill(os.getpid(), SIG), time.sleep(5))).start()",
    }[when]
    script = (
        "import atexit, os, sys, threading, time\n"
        f"SIG = {int(sig)}\n"
        "sys.argv[0] = 'granstress'\n"
        "from granstress.cli import main\n"
        f"{hook}\n"
        "sys.exit(main(['lattice', 'triangular']))\n"
    )
    r = subprocess.run(
        [sys.executable, "-c", script], cwd=tmp_path, capture_output=True, env=ENV,
        timeout=120, preexec_fn=default_sigint,
    )  # fmt: skip
    assert r.returncode == code, r.stderr.decode()
    if when == "at exit":
        assert r.stdout.startswith(b"{") and r.stdout.endswith(b"}\n")
    assert r.stderr.decode() == f"granstress: {word}\n"
