"""Statistics of a seed set for the ``mesolab verify`` report: a mean with its standard
error, the difference of two sets' means with its own, and the quartiles beside a median.
With them a trend resolved by its seeds is told from one inside their scatter
(``--seeds N``).
"""

from __future__ import annotations

import numpy as np


def difference(first, second, scale: float = 1.0, unit: str = "",
               decimals: int = 2) -> str:
    """``first - second`` of two seed sets' means with its standard error, as a check's
    note: ``"difference 0.35 +- 0.41 MPa"`` (``scale`` divides both; NaN error for
    single runs). Tells a trend resolved by its seeds from one inside their scatter."""
    (a, a_error), (b, b_error) = mean_error(first), mean_error(second)
    error = float(np.hypot(a_error, b_error))
    return (f"difference {(a - b) / scale:.{decimals}f} +- {error / scale:.{decimals}f}"
            + (f" {unit}" if unit else ""))


def resolved(first, second) -> bool:
    """Whether two seed sets' means differ by more than twice the difference's standard
    error (False when either set has one value): the report adds a row saying so when
    a trend check's sign is inside the seeds' scatter."""
    (a, a_error), (b, b_error) = mean_error(first), mean_error(second)
    return bool(abs(a - b) > 2.0 * np.hypot(a_error, b_error))


def scatter_difference(first, second, scale: float = 1.0, unit: str = "",
                       decimals: int = 2) -> str:
    """``std(first) - std(second)`` of two seed sets' sample standard deviations with
    its standard error, as a check's note (each std's error is std / sqrt(2 (n - 1)),
    the normal-sample approximation the report prints beside each std)."""
    errors = []
    stds = []
    for values in (first, second):
        values = np.asarray(values, dtype=float)
        std = float(np.std(values, ddof=1)) if len(values) > 1 else float("nan")
        stds.append(std)
        errors.append(std / np.sqrt(2 * (len(values) - 1)) if len(values) > 1 else float("nan"))
    error = float(np.hypot(*errors))
    return (f"difference {(stds[0] - stds[1]) / scale:.{decimals}f} +- "
            f"{error / scale:.{decimals}f}" + (f" {unit}" if unit else ""))


def quartiles(values) -> str:
    """The middle half of a seed set's values, ``"quartiles 0.24-2.12"``: the spread a
    median ductility comes with (its values range over two decades between seeds)."""
    low, high = np.nanpercentile(np.asarray(values, dtype=float), [25, 75])
    return f"quartiles {low:.2f}-{high:.2f}"


def finite_median(values) -> float:
    """Median of the finite values, NaN (without a warning) when there are none: a
    ductility is NaN for a run that never softened to half its peak."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    return float(np.median(values)) if len(values) else float("nan")


def mean_error(values) -> tuple[float, float]:
    """Mean and its standard error (sample std / sqrt(n); NaN for one value)."""
    values = np.asarray(values, dtype=float)
    error = float(np.std(values, ddof=1) / np.sqrt(len(values))) if len(values) > 1 else \
        float("nan")
    return float(np.mean(values)), error


def sign_test(wins: int, pairs: int) -> float:
    """One-sided p of a paired sign test: the chance of at least ``wins`` of ``pairs``
    seeds ranking a pair one way if each seed were a fair coin (ties count as losses).
    For trends whose per-seed values are not normal (a beam snaps or arrests its crack:
    the work ratio jumps by a decade), where a mean's standard error misleads."""
    from scipy.stats import binomtest

    return float(binomtest(wins, pairs, 0.5, alternative="greater").pvalue)
