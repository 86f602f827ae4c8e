"""Per-point flags of a DIC result. A point with any flag other than ``OK`` has NaN
displacement: results are marked, never silently wrong."""

from __future__ import annotations

import numpy as np

from mesolab.dic._kernels_icgn import (
    FLAG_DIVERGED,
    FLAG_LOW_CORRELATION,
    FLAG_NO_GUESS,
    FLAG_NO_TEXTURE,
    FLAG_NOT_CONVERGED,
    FLAG_OK,
    FLAG_OUTSIDE,
    FLAG_SEARCH_EDGE,
)

OK = FLAG_OK
NOT_CONVERGED = FLAG_NOT_CONVERGED
LOW_CORRELATION = FLAG_LOW_CORRELATION
OUTSIDE = FLAG_OUTSIDE
NO_TEXTURE = FLAG_NO_TEXTURE
DIVERGED = FLAG_DIVERGED
SEARCH_EDGE = FLAG_SEARCH_EDGE
NO_GUESS = FLAG_NO_GUESS

NAMES = {
    OK: "ok",
    NOT_CONVERGED: "not_converged",          # Gauss–Newton hit its iteration limit
    LOW_CORRELATION: "low_correlation",      # match quality below min_quality
    OUTSIDE: "outside_image",                # (warped) subset leaves the image
    NO_TEXTURE: "no_texture",                # flat subset: the match is undetermined
    DIVERGED: "diverged",                    # moved too far from its initial guess
    SEARCH_EDGE: "search_edge",              # integer peak on the search boundary
    NO_GUESS: "no_initial_guess",
}


def count(flags: np.ndarray) -> dict[str, int]:
    """Number of points per flag name (only flags that occur)."""
    values, counts = np.unique(np.asarray(flags), return_counts=True)
    return {NAMES.get(int(v), str(int(v))): int(c) for v, c in zip(values, counts, strict=True)}
