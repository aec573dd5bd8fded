"""Resource estimates: refusals with the estimate and the memory available; sizes and
times in words."""

from __future__ import annotations

import pytest

from granstress.core.errors import InputError
from granstress.core.estimates import Estimate, check_fits, format_bytes, format_seconds


def test_check_fits_and_formats():
    ok = Estimate("a small thing", 1e3, 1.0)
    check_fits(ok, "x", available=10**9)
    with pytest.raises(InputError, match="but this machine has 1 KiB of memory available"):
        check_fits(Estimate("a big thing", 1e6, 1.0), "x", available=1024)
    with pytest.raises(InputError, match="would take 31.7 years"):
        check_fits(Estimate("a long thing", 1.0, 1e9), "x", available=10**9)
    assert format_bytes(3 * 2**30) == "3 GiB" and format_seconds(7200) == "2 h"
