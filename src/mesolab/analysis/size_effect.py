"""Bažant's size-effect law fitted by Levenberg-Marquardt (Sect. 3.5, Eq. 3.6).

    sigma_N = B f_t / sqrt(1 + D / D0)                                        (3.6)

sigma_N the nominal strength, D the specimen size, D0 the transitional size and B a
dimensionless geometry factor. Only the product B f_t is identifiable from (D, sigma_N)
pairs; with a known f_t the fit reports B = (B f_t) / f_t. The thesis fitted B and D0
with a non-linear least-squares Marquardt-Levenberg algorithm (Fig. 3.19).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import OptimizeWarning, curve_fit

from mesolab.errors import InputError

#: A fitted D0 below this fraction of the smallest size puts every specimen at
#: D / D0 > 1000, on LEFM's asymptote sigma_N = B f_t sqrt(D0 / D) to within 0.05 %:
#: there only the product B f_t sqrt(D0) is determined, not B f_t and D0 apart.
LEFM_LIMIT = 1e-3


@dataclass(frozen=True)
class SizeEffectFit:
    """Fitted parameters of Eq. 3.6 and their standard errors.

    Attributes
    ----------
    b_ft, b_ft_error : float
        B f_t and its standard error, Pa (units of sigma_N).
    d0, d0_error : float
        Transitional size D0 and its standard error, m (units of D).
    b, b_error : float or None
        B = b_ft / f_t and its error, when ``tensile_strength`` was given.
    residual_rms : float
        Root-mean-square residual of sigma_N, Pa.
    """

    b_ft: float
    b_ft_error: float
    d0: float
    d0_error: float
    b: float | None
    b_error: float | None
    residual_rms: float

    def predict(self, size: np.ndarray | float) -> np.ndarray:
        """sigma_N of Eq. 3.6 at sizes ``size`` (m)."""
        return size_effect_law(np.asarray(size, dtype=np.float64), self.b_ft, self.d0)


def size_effect_law(size: np.ndarray, b_ft: float, d0: float) -> np.ndarray:
    """Eq. 3.6: B f_t / sqrt(1 + D / D0)."""
    return b_ft / np.sqrt(1.0 + size / d0)


def fit_size_effect(size: Sequence[float], strength: Sequence[float],
                    tensile_strength: float | None = None) -> SizeEffectFit:
    """Fit Eq. 3.6 to nominal strengths by Levenberg-Marquardt (``method='lm'``).

    Parameters
    ----------
    size : sequence of float
        Specimen sizes D, m (repeated sizes, e.g. several seeds, are fine).
    strength : sequence of float
        Nominal strengths sigma_N, Pa.
    tensile_strength : float, optional
        f_t, Pa, to report B itself.

    Returns
    -------
    SizeEffectFit

    Raises
    ------
    InputError
        Fewer than 3 distinct sizes, non-positive or non-finite values, a data set
        that does not fall with size (then D0 is not defined), or one that falls as fast
        as LEFM's D^-1/2 or faster (then the fit runs to D0 -> 0, B f_t -> infinity:
        a fitted D0 below ``LEFM_LIMIT`` times the smallest size).
    """
    size = np.asarray(size, dtype=np.float64).ravel()
    strength = np.asarray(strength, dtype=np.float64).ravel()
    if size.shape != strength.shape:
        raise InputError(f"size and strength must have equal length (got {size.size} and "
                         f"{strength.size})")
    if np.unique(size).size < 3:
        raise InputError(f"size must hold at least 3 distinct specimen sizes "
                         f"(got {np.unique(size).size})")
    for name, values in (("size", size), ("strength", strength)):
        if not (np.all(np.isfinite(values)) and np.all(values > 0)):
            raise InputError(f"{name} values must be finite and > 0 (got {values.tolist()})")
    if tensile_strength is not None and not tensile_strength > 0:
        raise InputError(f"tensile_strength must be > 0 Pa (got {tensile_strength!r})")
    # Start from the linear form 1/sigma^2 = 1/(B f_t)^2 + D / ((B f_t)^2 D0).
    slope, intercept = np.polyfit(size, 1.0 / strength**2, 1)
    if slope <= 0:
        raise InputError("strength must decrease with size for Eq. 3.6 to apply "
                         f"(fitted 1/sigma^2 slope {slope:.3g} <= 0)")
    intercept = max(intercept, 1e-3 / strength.max() ** 2)
    guess = (1.0 / np.sqrt(intercept), intercept / slope)
    # Fit in scaled variables so both parameters are of order one for the LM steps.
    size_scale, stress_scale = float(np.median(size)), float(np.median(strength))

    def model(scaled_size: np.ndarray, b_ft: float, d0: float) -> np.ndarray:
        return size_effect_law(scaled_size, b_ft, np.abs(d0))

    try:
        with warnings.catch_warnings():
            # a covariance that cannot be estimated (strengths nearly flat in D: D0 runs
            # off) comes back as infinite errors, which the fit reports as such
            warnings.simplefilter("ignore", OptimizeWarning)
            parameters, covariance = curve_fit(
                model, size / size_scale, strength / stress_scale,
                p0=(guess[0] / stress_scale, guess[1] / size_scale), method="lm",
                maxfev=10000)
    except RuntimeError as error:
        if _loglog_slope(size, strength) > -0.5:
            raise InputError(f"size-effect fit did not converge: {error}") from None
        # data at or past LEFM's slope: the fit wanders towards D0 -> 0, B f_t -> inf
        raise _lefm_error(size, strength) from None
    b_ft = float(parameters[0] * stress_scale)
    d0 = float(abs(parameters[1]) * size_scale)
    if d0 < LEFM_LIMIT * size.min():
        # converged onto the LEFM limit: B f_t and D0 are arbitrary (measured: 6e8 Pa and
        # 5e-8 m for sigma_N ~ D^-1/2 data), so no values are reported
        raise _lefm_error(size, strength)
    errors = np.sqrt(np.clip(np.diag(covariance), 0.0, np.inf))
    b_ft_error = float(errors[0] * stress_scale)
    d0_error = float(errors[1] * size_scale)
    residual = strength - size_effect_law(size, b_ft, d0)
    b = None if tensile_strength is None else b_ft / tensile_strength
    b_error = None if tensile_strength is None else b_ft_error / tensile_strength
    return SizeEffectFit(b_ft, b_ft_error, d0, d0_error, b, b_error,
                         float(np.sqrt(np.mean(residual**2))))


def _loglog_slope(size: np.ndarray, strength: np.ndarray) -> float:
    """Least-squares slope of log sigma_N against log D (Eq. 3.6: always > -1/2)."""
    return float(np.polyfit(np.log(size), np.log(strength), 1)[0])


def _lefm_error(size: np.ndarray, strength: np.ndarray) -> InputError:
    """The error for strengths on (or steeper than) LEFM's D^-1/2 asymptote."""
    # least-squares K of sigma_N = K D^-1/2, the only constant such data determine
    constant = float(np.sum(strength / np.sqrt(size)) / np.sum(1.0 / size))
    return InputError(
        f"strengths lie on LEFM's asymptote sigma_N ~ D^-1/2 or below it (log-log slope "
        f"{_loglog_slope(size, strength):.3f}; Eq. 3.6 is never steeper than -1/2): the fit "
        f"runs to D0 -> 0 and B f_t -> infinity, only B f_t sqrt(D0) = {constant:.4g} "
        f"(strength units x sqrt(size units)) is determined; smaller specimens are needed "
        f"to resolve D0")


def transitional_size(sizes: tuple[float, float], strengths: tuple[float, float]) -> float:
    """D0 of Eq. 3.6 through two specimens of similar shape (two points fix it exactly).

    With q = (sigma_1 / sigma_2)^2, Eq. 3.6 gives q (1 + D1 / D0) = 1 + D2 / D0, so
    D0 = (D2 - q D1) / (q - 1). D / D0 is Bazant's brittleness number (Bazant and Planas
    1998, Ch. 1): near 0 a structure fails by its strength (ductile, no size effect), far
    above 1 by linear elastic fracture mechanics (brittle).

    Parameters
    ----------
    sizes : (D1, D2), m, D1 < D2.
    strengths : their nominal strengths sigma_N, Pa (or any common unit).

    Returns
    -------
    float
        D0, m: ``inf`` when sigma_N does not fall with size (the strength limit), ``0``
        when it falls as fast as LEFM's D^-1/2 or faster.

    Raises
    ------
    InputError
        Sizes not increasing, or values not finite and > 0.
    """
    (small, large), (first, second) = sizes, strengths
    if not all(np.isfinite(v) and v > 0 for v in (small, large, first, second)):
        raise InputError(f"sizes and strengths must be finite and > 0 (got {sizes}, "
                         f"{strengths})")
    if not large > small:
        raise InputError(f"sizes must increase (got {sizes})")
    q = (first / second) ** 2
    if q <= 1.0:
        return float("inf")
    return max((large - q * small) / (q - 1.0), 0.0)


def plot_size_effect(size: Sequence[float], strength: Sequence[float], fit: SizeEffectFit,
                     path: str | Path, title: str = "Size effect (Eq. 3.6)") -> Path:
    """Write log sigma_N against log D with the fitted law (cf. Fig. 3.19) to ``path``.

    Also draws the strength criterion (horizontal, sigma_N = B f_t) and LEFM (slope -1/2)
    asymptotes. Uses the non-interactive Agg backend.
    """
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    size = np.asarray(size, dtype=np.float64)
    strength = np.asarray(strength, dtype=np.float64)
    figure = Figure(figsize=(5.0, 4.0))
    axes = figure.add_subplot()
    ratio = size / fit.d0
    line = np.geomspace(min(ratio.min(), 0.1), max(ratio.max(), 10.0), 200)
    axes.plot(np.log10(ratio), np.log10(strength / fit.b_ft), "o", label="data")
    axes.plot(np.log10(line), np.log10(1.0 / np.sqrt(1.0 + line)), "-",
              label=f"Eq. 3.6: B f_t = {fit.b_ft:.3g}, D0 = {fit.d0:.3g}")
    axes.plot(np.log10(line), np.zeros_like(line), ":", color="grey", label="strength")
    axes.plot(np.log10(line), -0.5 * np.log10(line), "--", color="grey", label="LEFM")
    axes.set_xlabel("log(D / D0)")
    axes.set_ylabel("log(sigma_N / (B f_t))")
    axes.set_title(title)
    axes.legend(fontsize="small")
    figure.tight_layout()
    path = Path(path)
    figure.savefig(path, dpi=120)
    return path
