"""Shared fixtures; every hypothesis test is derandomised."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import settings

# Every hypothesis test is derandomised (reproducible), whatever its own settings say.
settings.register_profile("granstress", derandomize=True, deadline=None)
settings.load_profile("granstress")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)
