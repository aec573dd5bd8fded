"""Fixtures of the CLI tests."""

from __future__ import annotations

from pathlib import Path

import pytest
from slabcases import triangular

from granstress.model.io import dumps_array


@pytest.fixture
def tri_file(tmp_path) -> Path:
    """The reference triangular FPA array (tests/slabcases.py) written to a file."""
    path = tmp_path / "tri.json"
    path.write_text(dumps_array(triangular()))
    return path
