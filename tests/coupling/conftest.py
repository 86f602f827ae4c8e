"""Shared helpers of the coupling tests: small systems so the suite stays fast."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
