"""The benchmark scripts that docs point to run and print what the docs say."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "bench"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(f"bench_{name}", BENCH / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_closed_form_table_agrees_with_the_engine_where_the_forms_apply() -> None:
    cf = _load("closedforms")
    rows = cf.distances(3)
    assert set(rows) == set(cf.ROWS)
    for key, values in rows.items():
        assert values, key
        if key == "honeycomb jittered":  # eq. 13 assumes midpoint contacts: must not apply
            assert min(values) > 1e-3
        else:
            assert max(values) < 1e-8, (key, max(values))


@pytest.mark.slow
def test_closed_form_script_prints_a_table() -> None:
    out = subprocess.run(
        [sys.executable, str(BENCH / "closedforms.py"), "--seeds", "2"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    lines = out.strip().splitlines()
    assert lines[0].startswith("| closed form | geometries |")
    assert len(lines) == 2 + len(_load("closedforms").ROWS)
