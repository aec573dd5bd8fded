"""``granstress analyze``: reports on the spec examples and one-line errors on bad input."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import granstress.cli.analyze as cli_analyze
from granstress.cli import main
from granstress.core.errors import InputError
from granstress.periodic.analysis import PeriodicAnalysis

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

#: name -> (class, self-stresses, stress dimension)
EXPECTED = {
    "triangular-frictionless": ("GL", 2, 2),
    "honeycomb-frictional": ("DL", 3, 3),
    "cubic-spheres": ("FPA", 3, 3),
}


def example(name: str) -> Path:
    path = EXAMPLES / f"{name}.json"
    return path


def run_main(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse errors
        rc = exc.code if isinstance(exc.code, int) else 1
    out, err = capsys.readouterr()
    return rc, out, err


def valid_doc() -> dict:
    return {
        "dimension": 2,
        "lattice": [[1.0, 0.0], [0.0, 1.0]],
        "grains": [{"name": "A", "center": [0.0, 0.0]}],
        "contacts": [
            {"between": ["A", "A"], "offset": [1, 0], "point": [0.5, 0.0], "normal": [1.0, 0.0]},
            {"between": ["A", "A"], "offset": [0, 1], "point": [0.0, 0.5], "normal": [0.0, 1.0]},
        ],
    }


def console_script() -> list[str]:
    exe = Path(sys.executable).parent / "granstress"
    if exe.is_file():
        return [str(exe)]
    found = shutil.which("granstress")
    if found:
        return [found]
    return [sys.executable, "-c", "import sys; from granstress.cli import main; sys.exit(main())"]


def plain_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("FORCE_COLOR", "TTY_COMPATIBLE")}
    env["COLUMNS"] = "100"
    return env


# ---------------------------------------------------------------------- examples
@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_examples_json(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = run_main(["analyze", str(example(name)), "--json"], capsys)
    assert rc == 0, err
    assert err == ""
    rep = json.loads(out)
    cls, s, sd = EXPECTED[name]
    assert rep["class"] == cls
    assert rep["self_stresses"] == s
    assert rep["stress_dimension"] == sd
    d = rep["dimension"]
    assert rep["unknowns"] == rep["equations"]
    assert rep["coordination"] == pytest.approx(rep["minimal_coordination"])
    # bases: orthonormal (Frobenius), complementary, symmetric
    A = np.array(rep["allowed_stresses"]).reshape(-1, d, d)
    N = np.array(rep["constitutive_equations"]).reshape(-1, d, d)
    assert len(A) == sd and len(A) + len(N) == d * (d + 1) // 2
    B = np.concatenate([A, N]).reshape(len(A) + len(N), -1)
    np.testing.assert_allclose(B @ B.T, np.eye(len(B)), atol=1e-10)
    np.testing.assert_allclose(A, np.swapaxes(A, 1, 2), atol=1e-12)
    for key in ("grains", "contacts", "zero_modes", "characteristic_directions"):
        assert key in rep


def test_honeycomb_rays_along_lattice_directions(capsys: pytest.CaptureFixture[str]) -> None:
    path = example("honeycomb-frictional")
    rc, out, _ = run_main(["analyze", str(path), "--json"], capsys)
    assert rc == 0
    rays = np.array(json.loads(out)["characteristic_directions"])
    lat = np.array(json.loads(path.read_text())["lattice"])
    dirs = [lat[0], lat[1], lat[1] - lat[0]]
    dirs = [v / np.linalg.norm(v) for v in dirs]
    assert rays.shape == (3, 2)
    for v in dirs:  # each lattice direction is a ray, up to sign
        assert min(abs(abs(float(r @ v)) - 1.0) for r in rays) < 1e-6


def test_rtol_reaches_the_rank_decisions(capsys: pytest.CaptureFixture[str]) -> None:
    path = str(example("honeycomb-frictional"))
    tols = []
    for rtol in ("1e-8", "1e-6"):
        rc, out, _ = run_main(["analyze", path, "--json", "--rtol", rtol], capsys)
        assert rc == 0
        rep = json.loads(out)
        assert rep["class"] == "DL"
        tols.append(rep["rank_decisions"][0]["tolerance"])
    assert tols[1] / tols[0] == pytest.approx(100.0)


def test_summary_shows_everything(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = run_main(["analyze", str(example("honeycomb-frictional"))], capsys)
    assert rc == 0 and err == ""
    assert "\x1b[" not in out  # not a terminal: no colour codes
    for text in (
        "Counts",
        "coordination",
        "self-stresses",
        "zero modes",
        "stress dimension",
        "DL",
        "sigma_3",
        "Constitutive equations",
        "hyperbolic",
        "60.000",
        "120.000",
        "Differential law",
        "T_1,x",
        "Rank decisions",
        "E(0)",
    ):
        assert text in out, text


def test_summary_gl_is_elliptic(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = run_main(["analyze", str(example("triangular-frictionless"))], capsys)
    assert rc == 0
    assert "GL" in out and "N_1" in out and "elliptic" in out
    assert "Differential law" not in out


def test_summary_3d_form(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = run_main(["analyze", str(example("cubic-spheres"))], capsys)
    assert rc == 0
    assert "FPA" in out and "kx ky kz" in out and "N_3" in out


def test_closed_form_notes_name_the_paper_equation(capsys: pytest.CaptureFixture[str]) -> None:
    """The summary compares the paper's closed form with the engine; --json carries it."""
    path = str(example("triangular-frictionless"))
    rc, out, _ = run_main(["analyze", path], capsys)
    assert rc == 0 and "Notes" in out and "closed form" in out
    rc, out, _ = run_main(["analyze", path, "--json"], capsys)
    cf = json.loads(out)["closed_form"]
    assert cf["kind"] == "triangular"
    assert cf["agrees"] is True and cf["distance"] < 1e-8


def test_stdin_dash(tmp_path: Path) -> None:
    proc = subprocess.run(
        [*console_script(), "analyze", "-", "--json"],
        input=json.dumps(valid_doc()),
        capture_output=True,
        text=True,
        env=plain_env(),
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["grains"] == 1


# ---------------------------------------------------------------------- subprocess
def test_subprocess_good_and_bad(tmp_path: Path) -> None:
    good = subprocess.run(
        [*console_script(), "analyze", str(example("cubic-spheres"))],
        capture_output=True,
        text=True,
        env=plain_env(),
        timeout=120,
    )
    assert good.returncode == 0, good.stderr
    assert "FPA" in good.stdout and "\x1b[" not in good.stdout
    bad = tmp_path / "bad.json"
    doc = valid_doc()
    doc["contacts"][1]["normal"] = [0.0, 0.0]
    bad.write_text(json.dumps(doc))
    proc = subprocess.run(
        [*console_script(), "analyze", str(bad), "--json"],
        capture_output=True,
        text=True,
        env=plain_env(),
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr == "granstress: error: contacts[1].normal: must not be the zero vector\n"


# ---------------------------------------------------------------------- malformed files
def _doc_text(**changes) -> str:
    doc = valid_doc()
    for key, fn in changes.items():
        doc = fn(doc) if key == "fn" else {**doc, key: fn}
    return json.dumps(doc)


def _contact(i: int, **fields):
    def fn(doc: dict) -> dict:
        doc["contacts"][i].update(fields)
        return doc

    return fn


BAD_FILES = [
    ("not-json", '{"dimension": 2,', "file: not valid JSON"),
    ("list", "[]", "file: the top level must be an object"),
    ("missing", json.dumps({k: v for k, v in valid_doc().items() if k != "grains"}), "grains:"),
    ("dim-type", _doc_text(dimension="2"), "dimension: must be an integer"),
    ("dim-4", _doc_text(dimension=4), "dimension: must be 2 or 3"),
    ("dim-3", _doc_text(dimension=3), "lattice: must have 3 lattice vectors"),
    (
        "nan",
        _doc_text(lattice=[[float("nan"), 0.0], [0.0, 1.0]]),
        "lattice[0][0]: must be a finite",
    ),
    (
        "singular",
        _doc_text(lattice=[[1.0, 1.0], [2.0, 2.0]]),
        "lattice: lattice vectors are linearly",
    ),
    ("row-length", _doc_text(lattice=[[1.0, 0.0], [0.0]]), "lattice[1]: must have length 2"),
    ("zero-normal", _doc_text(fn=_contact(1, normal=[0, 0])), "contacts[1].normal: must not be"),
    (
        "normal-len",
        _doc_text(fn=_contact(0, normal=[1, 0, 0])),
        "contacts[0].normal: must have length",
    ),
    (
        "unknown",
        _doc_text(fn=_contact(1, between=["A", "Q"])),
        "contacts[1].between[1]: unknown grain",
    ),
    (
        "between-3",
        _doc_text(fn=_contact(0, between=["A", "A", "A"])),
        "contacts[0].between: must name",
    ),
    (
        "offset-float",
        _doc_text(fn=_contact(0, offset=[1.5, 0])),
        "contacts[0].offset[0]: must be an int",
    ),
    (
        "offset-str",
        _doc_text(fn=_contact(0, offset=[1, "1"])),
        "contacts[0].offset[1]: must be an int",
    ),
    (
        "offset-bool",
        _doc_text(fn=_contact(0, offset=[True, 0])),
        "contacts[0].offset[0]: must be an int",
    ),
    (
        "self-0",
        _doc_text(fn=_contact(1, offset=[0, 0])),
        "contacts[1].offset: grain 'A' cannot touch",
    ),
    (
        "friction",
        _doc_text(fn=_contact(0, friction="yes")),
        "contacts[0].friction: must be true or",
    ),
    ("no-grains", _doc_text(grains=[]), "grains: at least one grain"),
    ("no-contacts", _doc_text(contacts=[]), "contacts: at least one contact"),
    (
        "dup-grain",
        _doc_text(grains=[{"name": "A", "center": [0, 0]}, {"name": "A", "center": [0.5, 0]}]),
        "grains[1].name: duplicate grain name 'A'",
    ),
    ("point-type", _doc_text(fn=_contact(0, point="0.5, 0")), "contacts[0].point: must be a list"),
    ("extra-field", _doc_text(fn=_contact(0, frition=True)), "contacts[0].frition: unknown field"),
    ("empty", "", "file: not valid JSON"),
]


@pytest.mark.parametrize(("name", "text", "expected"), BAD_FILES, ids=[b[0] for b in BAD_FILES])
@pytest.mark.parametrize("as_json", [False, True], ids=["summary", "json"])
def test_malformed_files(
    name: str,
    text: str,
    expected: str,
    as_json: bool,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    path = tmp_path / f"{name}.json"
    path.write_text(text)
    argv = ["analyze", str(path)] + (["--json"] if as_json else [])
    rc, out, err = run_main(argv, capsys)
    assert rc == 2
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("granstress: error: ")
    assert expected in lines[0]
    assert "Traceback" not in err


def test_missing_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = run_main(["analyze", str(tmp_path / "nope.json")], capsys)
    assert (rc, out) == (2, "")
    assert err.startswith("granstress: error: file: cannot read ")
    assert err.rstrip().endswith("No such file or directory")


@pytest.mark.parametrize("value", ["0", "-1e-8", "1", "2", "nan", "inf", "abc"])
def test_bad_rtol(value: str, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = run_main(["analyze", str(example("cubic-spheres")), f"--rtol={value}"], capsys)
    assert rc == 2
    assert out == ""
    assert "--rtol" in err


def test_analysis_failure_is_one_line(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    def broken(array, rtol, solver="auto", progress=None):
        raise np.linalg.LinAlgError("SVD did not converge\nin Linear Least Squares")

    monkeypatch.setattr(cli_analyze, "analyze", broken)
    rc, out, err = run_main(["analyze", str(example("cubic-spheres"))], capsys)
    assert (rc, out) == (2, "")
    assert err == (
        "granstress: error: analysis failed "
        "(LinAlgError: SVD did not converge in Linear Least Squares)\n"
    )


@pytest.mark.parametrize("as_json", [False, True])
def test_nothing_half_written(
    as_json: bool, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A failure late in building the output leaves stdout empty."""

    def late_failure(*_args):
        raise InputError("closed_form_notes", "cannot be shown")

    if as_json:
        monkeypatch.setattr(PeriodicAnalysis, "to_dict", late_failure)
    else:
        import granstress.cli.analyze as analyze_cli

        monkeypatch.setattr(analyze_cli, "_note_lines", late_failure)
    argv = ["analyze", str(example("honeycomb-frictional"))] + (["--json"] if as_json else [])
    rc, out, err = run_main(argv, capsys)
    assert (rc, out) == (2, "")
    assert err == "granstress: error: closed_form_notes: cannot be shown\n"


def test_non_finite_numbers_are_written_as_null(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """The report goes through granstress.core.serialize: strict JSON, NaN as null."""
    monkeypatch.setattr(PeriodicAnalysis, "to_dict", lambda self: {"coordination": float("nan")})
    rc, out, err = run_main(["analyze", str(example("cubic-spheres")), "--json"], capsys)
    assert (rc, err) == (0, "")
    assert json.loads(out) == {"coordination": None}
    assert "NaN" not in out


# ---------------------------------------------------------------------- progress
def _big_array():
    from granstress.model.generators import triangular

    return triangular(seed=3).supercell(np.array([[27, 0], [0, 28]]))  # 2268 unknowns


def test_big_analysis_reports_progress_on_stderr_only(tmp_path, capsys):
    from granstress.model.io import dumps_array

    path = tmp_path / "big.json"
    path.write_text(dumps_array(_big_array()))
    rc, out, err = run_main(["analyze", str(path), "--json"], capsys)
    assert rc == 0
    assert json.loads(out)["class"] == "GL"  # stdout holds the JSON alone
    prefix = "granstress analyze: "
    assert all(line.startswith(prefix) for line in err.splitlines())
    stages = [line[len(prefix) :].rsplit(" (", 1)[0] for line in err.splitlines()]
    assert stages == ["E(0)", "null spaces", "stresses", "done"]
    rc, out, err = run_main(["analyze", str(path), "--json", "--no-progress"], capsys)
    assert rc == 0 and err == ""


def test_small_analysis_is_quiet_unless_on_a_terminal(capsys):
    rc, _out, err = run_main(["analyze", str(example("honeycomb-frictional"))], capsys)
    assert rc == 0 and err == ""


class _Terminal:
    def __init__(self) -> None:
        self.text = []

    def isatty(self) -> bool:
        return True

    def write(self, s: str) -> int:
        self.text.append(s)
        return len(s)

    def flush(self) -> None:
        pass


def test_progress_reporter_choices():
    from granstress.model.io import load_array

    small = load_array(example("honeycomb-frictional"))
    with cli_analyze.progress_reporter(small, stream=_Terminal()) as cb:
        assert cb is not None  # a terminal always shows it
        cb("null spaces", 0.05)
    with cli_analyze.progress_reporter(small, enabled=False, stream=_Terminal()) as cb:
        assert cb is None
    with cli_analyze.progress_reporter(small, stream=open(os.devnull, "w")) as cb:  # noqa: SIM115
        assert cb is None


# ---------------------------------------------------------------------- forces and Bloch
FORMAT = (Path(__file__).resolve().parents[2] / "docs" / "format.md").read_text()


def _all_keys(obj: object) -> set[str]:
    out: set[str] = set()
    if isinstance(obj, dict):
        for k, v in obj.items():
            out |= {k} | _all_keys(v)
    elif isinstance(obj, list):
        for v in obj:
            out |= _all_keys(v)
    return out


@pytest.fixture(scope="module")
def packing_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A harmonic jammed disk packing at p = 1e-5 with its contact forces."""
    from granstress.model.io import dumps_array
    from granstress.model.packings.jamming import jam

    path = tmp_path_factory.mktemp("packing") / "packing.json"
    path.write_text(dumps_array(jam(2, 32, 1e-5, seed=1).to_array()))
    return path


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_examples_without_forces_have_no_new_blocks(
    name: str, capsys: pytest.CaptureFixture[str]
) -> None:
    rc, out, _ = run_main(["analyze", str(example(name)), "--json"], capsys)
    assert rc == 0
    rep = json.loads(out)
    assert "measured_forces" not in rep and "bloch_scan" not in rep
    rc, text, _ = run_main(["analyze", str(example(name))], capsys)
    assert "Measured forces" not in text and "Bloch scan" not in text


def test_measured_forces_block(packing_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = run_main(["analyze", str(packing_file), "--json"], capsys)
    assert rc == 0, err
    rep = json.loads(out)
    mf = rep["measured_forces"]
    assert mf["complete"] is True and mf["given"] == rep["contacts"]
    assert mf["self_stresses"] == rep["self_stresses"] == 1
    assert mf["prediction_unique"] is True
    assert mf["force_balance_residual"] < 1e-8
    assert mf["force_outside_self_stresses"] < 1e-8
    assert mf["prediction_deviation"] < 1e-8
    assert mf["pressure"] == pytest.approx(1e-5, rel=1e-2)
    # the contract fields are those of the array without forces
    bare = json.loads(packing_file.read_text())
    for c in bare["contacts"]:
        c.pop("force", None)
    plain = packing_file.with_name("bare.json")
    plain.write_text(json.dumps(bare))
    rc, out2, _ = run_main(["analyze", str(plain), "--json"], capsys)
    rep2 = json.loads(out2)
    assert "measured_forces" not in rep2
    rep.pop("measured_forces")
    assert rep == rep2
    missing = sorted(k for k in _all_keys(mf) if f"`{k}`" not in FORMAT)
    assert not missing, f"keys missing from docs/format.md: {missing}"
    rc, text, _ = run_main(["analyze", str(packing_file)], capsys)
    assert rc == 0
    assert "Measured forces" in text and "prediction deviation" in text


def test_partial_forces_are_not_compared(
    packing_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = json.loads(packing_file.read_text())
    del doc["contacts"][0]["force"]
    path = tmp_path / "partial.json"
    path.write_text(json.dumps(doc))
    rc, out, err = run_main(["analyze", str(path), "--json"], capsys)
    assert rc == 0, err
    mf = json.loads(out)["measured_forces"]
    assert mf == {"complete": False, "given": len(doc["contacts"]) - 1,
                  "contacts": len(doc["contacts"])}  # fmt: skip
    rc, text, _ = run_main(["analyze", str(path)], capsys)
    assert "not compared" in text


def test_bloch_scan_square_lattice(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = run_main(["lattice", "square_disks"], capsys)
    path = tmp_path / "square.json"
    path.write_text(out)
    png = tmp_path / "scan.png"
    argv = ["analyze", str(path), "--bloch-scan", "4", "--bloch-plot", str(png), "--json"]
    rc, out, err = run_main(argv, capsys)
    assert rc == 0, err
    rep = json.loads(out)
    scan = rep["bloch_scan"]
    assert scan["rigid_in_box"] is True and scan["rigid_tiling"] is False
    assert scan["flagged_points"] == 6 and scan["grid"] == 4
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    missing = sorted(k for k in _all_keys(scan) if f"`{k}`" not in FORMAT)
    assert not missing, f"keys missing from docs/format.md: {missing}"
    rc, text, _ = run_main(["analyze", str(path), "--bloch-scan", "4"], capsys)
    assert rc == 0 and "Bloch scan (4^2 points)" in text and "rigid as a tiling" in text
    assert "1 zero mode(s) at q = (0, 0.25)" in text


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--bloch-scan", "0"], "--bloch-scan"),
        (["--bloch-scan", "x"], "--bloch-scan"),
        (["--bloch-plot", "p.png"], "--bloch-plot: needs --bloch-scan N"),
        (["--bloch-scan", "2", "--bloch-plot", "p.txt"], "--bloch-plot"),
        (["--bloch-scan", "2", "--bloch-plot", "no/such/dir/p.png"], "does not exist"),
    ],
)
def test_bloch_option_errors(
    extra: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:  # fmt: skip
    monkeypatch.chdir(tmp_path)
    rc, out, err = run_main(["analyze", str(example("triangular-frictionless")), *extra], capsys)
    assert (rc, out) == (2, "")
    assert len(err.strip().splitlines()) == 1 and message in err
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_analysis_warnings_reach_stderr_and_the_summary(tmp_path, capsys):
    """An unclear sparse rank decision (honeycomb with its intracell contact moved by
    1e-9) is said on stderr and in the summary, and the JSON carries it."""
    import numpy as np

    from granstress.model.generators import generate
    from granstress.model.io import dumps_array

    arr = generate("honeycomb", c=[1e-9, 0.0]).supercell(np.diag([6, 7]))
    f = tmp_path / "hc.json"
    f.write_text(dumps_array(arr))
    assert main(["analyze", str(f), "--solver", "sparse", "--no-progress"]) == 0
    out, err = capsys.readouterr()
    assert "granstress: warning:" in err and "not clear" in err
    assert "warning:" in out and "not clear" in out
    assert main(["analyze", str(f), "--solver", "sparse", "--json", "--no-progress"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["warnings"] and "not clear" in doc["warnings"][0]


def test_an_array_scaled_by_1e160_is_analysed_like_the_original(tmp_path, capsys):
    from granstress.model.generators import generate
    from granstress.model.io import dumps_array

    a = generate("triangular", seed=2)
    for name, arr in (("one.json", a), ("big.json", a.transformed(scale=1e160))):
        (tmp_path / name).write_text(dumps_array(arr))
    docs = []
    for name in ("one.json", "big.json"):
        assert main(["analyze", str(tmp_path / name), "--json"]) == 0
        out, err = capsys.readouterr()
        assert "Warning" not in err and "warning" not in err
        docs.append(json.loads(out))
    one, big = docs
    for key in ("class", "self_stresses", "zero_modes", "stress_dimension"):
        assert one[key] == big[key], key
    np.testing.assert_allclose(
        np.abs(big["constitutive_equations"]), np.abs(one["constitutive_equations"]), atol=1e-9
    )


def test_every_command_of_the_table_is_registered_under_its_name():
    import argparse

    from granstress.cli import COMMANDS, build_parser

    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert list(action.choices) == [name for name, _ in COMMANDS]
