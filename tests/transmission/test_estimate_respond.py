"""The memory and time estimate of a slab response grows with its size and solver."""

from __future__ import annotations

import pytest
from slabcases import triangular

from granstress.core.errors import InputError
from granstress.core.estimates import check_fits
from granstress.transmission.pointload import estimate_respond


def test_estimates_grow_with_the_sizes_and_the_solver():
    arr = triangular()
    a = estimate_respond(arr, 100, 100)
    b = estimate_respond(arr, 1000, 100)
    c = estimate_respond(arr, 1000, 1000)
    assert a.bytes < b.bytes < c.bytes and a.seconds < b.seconds < c.seconds
    walls = estimate_respond(arr, 1000, 1000, sides="walls")
    stream = estimate_respond(arr, 1000, 1000, stream_depths=True)
    assert stream.bytes < c.bytes < walls.bytes
    assert "1000 x 1000 slab (3e+06 unknowns)" in c.what
    huge = estimate_respond(arr, 10**200, 10**200)
    with pytest.raises(InputError, match="needs about"):
        check_fits(huge, "width")
