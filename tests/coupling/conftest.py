"""Shared helpers of the coupling tests: small systems so the suite stays fast."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(1, str(Path(__file__).parents[1] / "dem"))   # the DEM's references
