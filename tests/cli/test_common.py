"""The CLI's shared helpers: one number parser family, figures at the exact path,
standard output before the files, one progress reporter."""

from __future__ import annotations

import argparse
import io

import pytest

from granstress.cli import common
from granstress.cli.common import (
    Outputs,
    Progress,
    check_plot_path,
    emit,
    option_type,
    parse_float,
    parse_int,
    parse_ints,
)
from granstress.cli.output import OutputError
from granstress.core.errors import InputError
from granstress.core.estimates import Estimate


@pytest.mark.parametrize(
    ("text", "kwargs", "value"),
    [("7", {}, 7), ("-3", {}, -3), ("1e6", {}, 10**6), (" 4 ", {}, 4), ("2.0", {}, 2)],
)
def test_integers(text, kwargs, value):
    assert parse_int(text, "depth", **kwargs) == value


@pytest.mark.parametrize(
    ("text", "kwargs", "message"),
    [
        ("x", {}, "depth: must be an integer, got 'x'"),
        ("1.5", {}, "depth: must be an integer, got '1.5'"),
        ("inf", {}, "depth: must be an integer, got 'inf'"),
        ("0", {"low": 1}, "depth: must be at least 1, got 0"),
        ("9" * 400, {"high": 10}, "depth: must be at most 10, got a 400-digit number"),
    ],
)
def test_integer_errors_are_one_style(text, kwargs, message):
    with pytest.raises(InputError) as info:
        parse_int(text, "depth", **kwargs)
    assert str(info.value) == message


@pytest.mark.parametrize(
    ("text", "kwargs", "message"),
    [
        ("abc", {}, "gap: must be a number, got 'abc'"),
        ("nan", {}, "gap: must be finite, got 'nan'"),
        ("-1e400", {}, "gap: must be finite, got '-1e400'"),
        ("-0.5", {"low": 0.0}, "gap: must be at least 0.0, got -0.5"),
        ("0", {"positive": True}, "gap: must be positive, got 0"),
    ],
)
def test_float_errors_are_one_style(text, kwargs, message):
    with pytest.raises(InputError) as info:
        parse_float(text, "gap", **kwargs)
    assert str(info.value) == message


def test_lists_and_argparse_types_share_the_parsers():
    assert parse_ints(None, "at") is None and parse_ints(["1", "2"], "at") == [1, 2]
    convert = option_type(parse_float, low=0.0)
    assert convert("0.25") == 0.25
    with pytest.raises(argparse.ArgumentTypeError, match="^must be at least 0.0, got -1.0$"):
        convert("-1")


@pytest.mark.parametrize(
    ("path", "message"),
    [
        ("", "plot: the file name must not be empty"),
        ("out.txt", "plot: unsupported suffix '.txt'"),
        ("out.json", "plot: unsupported suffix '.json'"),
        ("noext", "plot: 'noext' has no suffix"),
        ("/dev/full", "plot: '/dev/full' has no suffix"),
    ],
)
def test_plot_paths_are_refused_before_any_work(tmp_path, monkeypatch, path, message):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError, match=message.replace("(", r"\(")):
        check_plot_path(path)
    assert list(tmp_path.iterdir()) == []


def test_a_plot_path_is_kept_exactly(tmp_path):
    assert check_plot_path(None) is None
    assert check_plot_path(tmp_path / "a.SVG") == tmp_path / "a.SVG"
    src = tmp_path / "in.png"
    src.write_bytes(b"x")
    with pytest.raises(InputError, match="refusing to overwrite an input"):
        check_plot_path(src, inputs=[src])


def test_emit_leaves_no_file_when_standard_output_fails(tmp_path, monkeypatch):
    def closed(text: str) -> None:
        raise OutputError("cannot write to standard output: the reader closed the pipe")

    monkeypatch.setattr(common, "write_stdout", closed)
    target = tmp_path / "out.json"
    outputs = Outputs()
    outputs.stage(target, lambda tmp: tmp.write_text("{}"), "-o")
    with pytest.raises(OutputError):
        emit("{}", outputs)
    assert list(tmp_path.iterdir()) == []


def test_emit_writes_then_commits(tmp_path, capsys):
    target = tmp_path / "out.json"
    with Outputs() as outputs:
        outputs.stage(target, lambda tmp: tmp.write_text("{}"), "-o")
        emit("done", outputs)
    assert capsys.readouterr().out == "done\n" and target.read_text() == "{}"


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_is_off_with_no_progress_and_plain_only_when_slow():
    slow, quick = Estimate("a big job", 1.0, 1e4), Estimate("a small job", 1.0, 0.01)
    out = io.StringIO()
    with Progress("respond", slow, enabled=False, stream=out) as p:
        p("solving", 0.5)
    with Progress("respond", quick, stream=out) as p:
        p("solving", 0.5)
    assert out.getvalue() == ""
    with Progress("respond", slow, stream=out, every=1e3) as p:
        p("solving", 0.5)
    lines = out.getvalue().splitlines()
    assert lines[0] == "granstress respond: a big job: about 1 B and 2.8 h estimated"
    assert lines[1].startswith("granstress respond: solving (50%, ")
    tty = _Tty()
    with Progress("jam", None, stream=tty) as p:
        assert p.bar is not None and not p.plain
        p("minimising", 0.25)
