"""Shared synthetic images for the DIC tests (small, so the suite stays fast)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

from mesolab.dic import synthetic  # noqa: E402


@pytest.fixture(scope="session")
def speckle():
    """A 160x160 px periodic speckle of 4 px dots (pattern, reference image)."""
    pattern = synthetic.SpecklePattern((160, 160), size=4.0, seed=7)
    return pattern, synthetic.render(pattern, (160, 160))


@pytest.fixture(scope="session")
def rng():
    return np.random.default_rng(1234)
