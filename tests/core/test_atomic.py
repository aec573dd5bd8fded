"""The one atomic-write helper: whole files or nothing, never over an input or a node."""

from __future__ import annotations

import errno
import os
import stat

import pytest

from granstress.core import atomic
from granstress.core.atomic import (
    WriteError,
    atomic_output,
    atomic_path,
    check_output_path,
)
from granstress.core.errors import InputError


def _umask() -> int:
    m = os.umask(0o022)
    os.umask(m)
    return m


def _names(folder) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_a_new_file_is_written_whole_with_the_usual_mode(tmp_path):
    target = tmp_path / "out.json"
    with atomic_output(target) as fh:
        fh.write("{}\n")
        assert _names(tmp_path)[0].startswith(".out.tmp-")  # only the temporary so far
        assert not target.exists()
    assert target.read_text() == "{}\n"
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~_umask()
    assert _names(tmp_path) == ["out.json"]


def test_a_replaced_file_keeps_its_permission_bits_and_perm_overrides(tmp_path):
    target = tmp_path / "out.json"
    target.write_text("old")
    target.chmod(0o640)
    with atomic_output(target, "wb") as fh:
        fh.write(b"new")
    assert target.read_bytes() == b"new"
    assert stat.S_IMODE(target.stat().st_mode) == 0o640
    with atomic_path(target, perm=0o600) as tmp:
        tmp.write_text("newer")
    assert stat.S_IMODE(target.stat().st_mode) == 0o600


def test_an_error_in_the_block_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "out.json"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_output(target) as fh:
        fh.write("half")
        raise RuntimeError
    with pytest.raises(KeyboardInterrupt), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise KeyboardInterrupt
    assert target.read_text() == "old"
    assert _names(tmp_path) == ["out.json"]


@pytest.mark.parametrize("code", [errno.EBUSY, errno.EISDIR, errno.ENOSPC])
def test_a_failed_rename_is_one_error_naming_the_target_and_leaves_nothing(
    tmp_path, monkeypatch, code
):
    target = tmp_path / "out.json"

    def refuse(src, dst):
        raise OSError(code, os.strerror(code))

    monkeypatch.setattr(atomic.os, "replace", refuse)
    with pytest.raises(WriteError) as info, atomic_output(target, field="-o") as fh:
        fh.write("x")
    assert str(info.value) == f"-o: cannot write {str(target)!r}: {os.strerror(code)}"
    assert _names(tmp_path) == []


def test_a_symbolic_link_keeps_pointing_at_the_replaced_file(tmp_path):
    (tmp_path / "real.json").write_text("old")
    (tmp_path / "link.json").symlink_to("real.json")
    with atomic_output(tmp_path / "link.json") as fh:
        fh.write("new")
    assert (tmp_path / "link.json").is_symlink()
    assert (tmp_path / "real.json").read_text() == "new"


def test_an_input_is_refused_by_any_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    src = tmp_path / "in.json"
    src.write_text("input")
    os.link(src, tmp_path / "hard.json")
    (tmp_path / "soft.json").symlink_to("in.json")
    for name in ("in.json", str(src), "./in.json", "hard.json", "soft.json"):
        with pytest.raises(InputError, match="refusing to overwrite an input"):
            with atomic_output(name, inputs=["-", None, "in.json"], field="-o") as fh:
                fh.write("x")
    assert src.read_text() == "input"
    assert _names(tmp_path) == ["hard.json", "in.json", "soft.json"]


def test_read_only_files_folders_and_fifos_are_refused(tmp_path):
    ro = tmp_path / "ro.json"
    ro.write_text("keep")
    ro.chmod(0o444)
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "dir").mkdir()
    cases = {
        ro: "is read-only: not replaced",
        tmp_path / "fifo": "is a FIFO (named pipe)",
        tmp_path / "dir": "is a folder",
        f"{tmp_path}/dir/": "is a folder, not a file name",
        tmp_path / "no" / "x.json": "does not exist",
        ro / "x.json": "is a file, not a folder",
        "": "must not be empty",
        "a\0b": "NUL",
        "/dev/new.json": "cannot write under /dev",
        "/proc/x.json": "cannot write under /proc",
        tmp_path / ("x" * 300): "too long",
    }
    for path, message in cases.items():
        with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
            check_output_path(path, field="-o")
    assert ro.read_text() == "keep" and stat.S_IMODE(ro.stat().st_mode) == 0o444
    assert stat.S_ISFIFO((tmp_path / "fifo").stat().st_mode)


def test_character_devices_are_written_straight_through(tmp_path):
    before = os.stat("/dev/null")
    with atomic_output("/dev/null") as fh:
        fh.write("gone")
    after = os.stat("/dev/null")
    assert stat.S_ISCHR(after.st_mode) and after.st_ino == before.st_ino
    assert check_output_path("/dev/null").direct


def test_dev_full_is_one_input_error_and_stays_a_device():
    with pytest.raises(InputError) as info, atomic_output("/dev/full", field="-o") as fh:
        fh.write("x" * 10)
    assert str(info.value) == "-o: cannot write '/dev/full': No space left on device"
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)
    with pytest.raises(InputError, match="No space left"), atomic_path("/dev/full") as p:
        with open(p, "w") as fh:
            fh.write("x")


def test_a_temporary_is_registered_until_it_is_moved(tmp_path):
    from granstress.core import estimates

    with atomic_path(tmp_path / "a.txt") as tmp:
        assert os.fspath(tmp) in estimates._TEMPORARY
        estimates.remove_temporaries()  # what a terminating signal does
        assert not tmp.exists()
        tmp.write_text("again")
    assert os.fspath(tmp) not in estimates._TEMPORARY
