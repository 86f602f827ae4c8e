"""Grading curves of concrete aggregate and diameter lists that fill a fraction (Sect. 2.2).

A grading curve gives the percentage ``p(D)`` of aggregate (by mass, i.e. by volume for
a constant density) passing a sieve of size ``D``. Three kinds are supported:

* the Fuller curve, Eq. 2.3: ``p = 100 sqrt(D / D_max)``;
* tabulated sieve curves, ``[(sieve size in m, passing %), ...]``, interpolated linearly
  in ``log D`` between sieves (the usual way a sieve curve is drawn), with named presets
  (:data:`PRESETS`);
* the 2D Walraven distribution (Walraven 1980, thesis ref. [160], used by van Mier and
  Schlangen, ref. [154]): the fraction of a plane cross-section through a Fuller-graded
  3D aggregate set that is covered by intersection circles of diameter < D.

:func:`aggregate_diameters` turns a curve into a list of diameters (largest first) that
fill a target area fraction (2D) or volume fraction (3D) of a specimen, the method the
thesis uses (Sect. 4.5.2, Fig. 2.10: "a certain amount of aggregates with diameters
d_1 ... d_n is generated to fit the grading curve").
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mesolab.errors import InputError

#: Default smallest aggregate diameter discretised on the lattice, m (Sect. 2.2, 4.5.2).
D_MIN_DEFAULT = 0.002

# Sieve tables of the presets, (size in mm, passing %). The thesis shows Fig. 3.14 and
# Figs. 5.16-5.18 only as pictures; the text gives d50 and the size range, and these
# tables are built to honour exactly those numbers (see PRESETS for each one's source).
_SAND_FIG_3_14 = ((0.063, 0.0), (0.125, 4.0), (0.25, 18.0), (0.5, 50.0), (1.0, 76.0),
                  (2.0, 93.0), (4.0, 100.0))
_GRAVEL_FIG_3_14 = ((0.063, 0.0), (0.125, 3.0), (0.25, 10.0), (0.5, 22.0), (1.0, 36.0),
                    (2.0, 50.0), (4.0, 64.0), (8.0, 81.0), (16.0, 100.0))
_FIG_5_17 = ((2.0, 0.0), (3.5, 50.0), (5.0, 75.0), (8.0, 100.0))
_FIG_5_18 = ((2.0, 0.0), (4.0, 10.0), (8.0, 25.0), (12.0, 50.0), (16.0, 100.0))

#: Named sieve curves: name -> ((sieve size m, passing %), ...) and where it comes from.
PRESETS: dict[str, tuple[tuple[tuple[float, float], ...], str]] = {
    "sand": (tuple((d * 1e-3, p) for d, p in _SAND_FIG_3_14),
             "Fig. 3.14 sand: d50 = 0.5 mm, d_a = 4 mm (Sect. 3.4, 3.5); intermediate "
             "sieves assumed, the figure is not in the text"),
    "gravel": (tuple((d * 1e-3, p) for d, p in _GRAVEL_FIG_3_14),
               "Fig. 3.14 gravel: d50 = 2.0 mm, d_a = 16 mm (Sect. 3.4, 3.5); "
               "intermediate sieves assumed, the figure is not in the text"),
    "fig5.17": (tuple((d * 1e-3, p) for d, p in _FIG_5_17),
                "Figs. 5.16, 5.17, 5.19, 5.21: range 2-8 mm, d50 = 3.5 mm (Sect. 5.2, 5.3); "
                "curve between the given points assumed"),
    "fig5.18": (tuple((d * 1e-3, p) for d, p in _FIG_5_18),
                "Figs. 5.18, 5.20, 5.33-5.35: range 2-16 mm, d50 = 12 mm (Sect. 5.3, 5.8); "
                "curve between the given points assumed"),
}

# Walraven's polynomial (Walraven 1980, ref. [160]; Schlangen & van Mier): with
# x = D/D_max, P_c(D < D0) = P_k (1.065 x^0.5 - 0.053 x^4 - 0.012 x^6 - 0.0045 x^8
# + 0.0025 x^10) for a Fuller curve, P_k the aggregate volume fraction.
_WALRAVEN_POWERS = np.array([0.5, 4.0, 6.0, 8.0, 10.0])
_WALRAVEN_COEFFICIENTS = np.array([1.065, -0.053, -0.012, -0.0045, 0.0025])


def fuller_passing(diameter: np.ndarray | float, d_max: float) -> np.ndarray:
    """Fuller curve, Eq. 2.3: percentage passing a sieve of size ``diameter``.

    Parameters
    ----------
    diameter : array_like
        Sieve sizes D, m.
    d_max : float
        Largest aggregate diameter D_max, m.

    Returns
    -------
    ndarray
        ``p = 100 sqrt(D / D_max)``, clipped to [0, 100] %.
    """
    _positive("d_max", d_max)
    ratio = np.clip(np.asarray(diameter, dtype=np.float64) / d_max, 0.0, 1.0)
    return 100.0 * np.sqrt(ratio)


def walraven_cross_section(diameter: np.ndarray | float, d_max: float,
                           volume_fraction: float = 1.0) -> np.ndarray:
    """Walraven's 2D distribution: area fraction of a section cut by circles < D.

    The probability that a point of an arbitrary plane cross-section through a 3D
    specimen with a Fuller-graded aggregate (volume fraction ``P_k``) lies inside an
    intersection circle of diameter less than ``D`` (Walraven 1980, thesis refs.
    [154, 160], Sect. 2.2)::

        P_c(D) = P_k (1.065 x^0.5 - 0.053 x^4 - 0.012 x^6 - 0.0045 x^8 + 0.0025 x^10),
        x = D / D_max.

    Parameters
    ----------
    diameter : array_like
        Circle diameters D, m.
    d_max : float
        Largest aggregate diameter D_max, m.
    volume_fraction : float
        Aggregate volume fraction P_k (0, 1].

    Returns
    -------
    ndarray
        P_c, dimensionless (P_c(D_max) = 0.998 P_k, the polynomial's own value).
    """
    _positive("d_max", d_max)
    if not 0.0 < volume_fraction <= 1.0:
        raise InputError(f"volume_fraction must be in (0, 1] (got {volume_fraction!r})")
    ratio = np.clip(np.asarray(diameter, dtype=np.float64) / d_max, 0.0, 1.0)
    powers = ratio[..., None] ** _WALRAVEN_POWERS
    return volume_fraction * (powers @ _WALRAVEN_COEFFICIENTS)


@dataclass(frozen=True)
class Grading:
    """A cumulative grading curve ``p(D)`` in %, callable on sieve sizes in m.

    Attributes
    ----------
    kind : str
        ``"fuller"``, ``"walraven"`` or ``"table"``.
    d_max : float
        Largest diameter, m: p(d_max) = 100 %.
    sizes, passing : ndarray
        Sieve sizes (m) and passing (%) of a tabulated curve (empty otherwise).
    source : str
        Where the curve comes from.
    """

    kind: str
    d_max: float
    sizes: np.ndarray
    passing: np.ndarray
    source: str = ""

    def __call__(self, diameter: np.ndarray | float) -> np.ndarray:
        """Percentage passing sieves of size ``diameter`` (m)."""
        if self.kind == "fuller":
            return fuller_passing(diameter, self.d_max)
        if self.kind == "walraven":
            # Normalised so that the whole aggregate passes D_max (the polynomial ends
            # at 0.998, not 1); the area distribution among sizes is Walraven's.
            top = walraven_cross_section(self.d_max, self.d_max)
            return 100.0 * walraven_cross_section(diameter, self.d_max) / top
        diameter = np.asarray(diameter, dtype=np.float64)
        log_d = np.log(np.clip(diameter, self.sizes[0], self.sizes[-1]))
        return np.interp(log_d, np.log(self.sizes), self.passing)


def make_grading(grading: str | Sequence[Sequence[float]], d_max: float | None = None
                 ) -> Grading:
    """Build a grading curve from a preset name, ``"fuller"``, ``"walraven"`` or a table.

    Parameters
    ----------
    grading : str or sequence of (size m, passing %)
        A name in :data:`PRESETS`, ``"fuller"`` (Eq. 2.3), ``"walraven"`` (2D section of
        a Fuller aggregate), or a sieve table with increasing sizes, non-decreasing
        passing values from >= 0 to 100 %.
    d_max : float, optional
        Largest diameter, m. Required for ``"fuller"`` and ``"walraven"``. For a table,
        when given, the curve is truncated there and rescaled to 100 % at ``d_max``.

    Returns
    -------
    Grading
    """
    if d_max is not None:
        _positive("d_max", d_max)
    if isinstance(grading, str):
        name = grading.strip().lower()
        if name in ("fuller", "walraven"):
            if d_max is None:
                raise InputError(f"d_max is required for grading {name!r} (got None)")
            source = ("Eq. 2.3 (Fuller)" if name == "fuller"
                      else "Walraven 1980 [160], 2D section of a Fuller aggregate")
            return Grading(name, float(d_max), np.empty(0), np.empty(0), source)
        if name not in PRESETS:
            known = ", ".join(["fuller", "walraven", *PRESETS])
            raise InputError(f"grading must be one of {known} or a table of "
                             f"(size m, passing %) (got {grading!r})")
        table, source = PRESETS[name]
    else:
        table, source = grading, "user table"
    try:
        array = np.asarray(table, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"grading table must be rows of (size m, passing %) "
                         f"(got {grading!r})") from None
    if array.ndim != 2 or array.shape[1] != 2 or array.shape[0] < 2:
        raise InputError(f"grading table must have >= 2 rows of (size m, passing %) "
                         f"(got shape {array.shape})")
    sizes, passing = array[:, 0].copy(), array[:, 1].copy()
    if not (np.all(np.isfinite(array)) and np.all(sizes > 0) and np.all(np.diff(sizes) > 0)):
        raise InputError(f"grading sieve sizes must be positive and increasing, m "
                         f"(got {sizes.tolist()})")
    if (np.any(np.diff(passing) < 0) or passing[0] < 0 or passing[-1] != 100.0):
        raise InputError(f"grading passing % must be non-decreasing from >= 0 to 100 "
                         f"(got {passing.tolist()})")
    grading_curve = Grading("table", float(sizes[-1]), sizes, passing, source)
    if d_max is not None and d_max < sizes[-1]:
        if d_max <= sizes[0]:
            raise InputError(f"d_max must exceed the smallest sieve {sizes[0]} m "
                             f"(got {d_max})")
        top = float(grading_curve(d_max))
        if not top > 0:
            # nothing passes d_max: no curve is left to rescale to 100 %
            raise InputError(f"d_max must exceed {sizes[passing <= 0][-1]} m, the largest "
                             f"sieve that passes 0 % (got {d_max})")
        keep = sizes < d_max
        sizes = np.append(sizes[keep], d_max)
        passing = np.append(passing[keep], top) * (100.0 / top)
        grading_curve = Grading("table", float(d_max), sizes, passing,
                                source + f", truncated at {d_max} m")
    return grading_curve


def sieve_fractions(grading: Grading, edges: np.ndarray) -> np.ndarray:
    """Share of the material between consecutive sieve ``edges`` (m), renormalised to 1.

    This is the target amount per size interval used by :func:`aggregate_diameters` and
    the reference against which a generated set is checked.
    """
    passing = grading(np.asarray(edges, dtype=np.float64))
    share = np.diff(passing)
    total = share.sum()
    if total <= 0:
        raise InputError(f"grading passes no material between {edges[0]} and {edges[-1]} m")
    return share / total


def aggregate_diameters(grading: str | Sequence[Sequence[float]] | Grading,
                        size: Sequence[float], fraction: float,
                        rng: np.random.Generator, d_min: float = D_MIN_DEFAULT,
                        d_max: float | None = None, bins: int = 64) -> np.ndarray:
    """Diameters, largest first, that fill ``fraction`` of a specimen (Sect. 4.5.2).

    The curve is restricted to [d_min, d_max] and renormalised: ``fraction`` is the
    area (2D) or volume (3D) fraction of the aggregates that are discretised (the
    thesis's "aggregate density", with the part below 2 mm left in the matrix,
    Sect. 5.3). In 2D the curve's mass percentages are read as area percentages, the
    thesis's own approach; use ``"walraven"`` to get the 2D section of a 3D Fuller
    aggregate instead. [d_min, d_max] is split into ``bins`` geometric intervals; each
    gets its share of the target measure (:func:`sieve_fractions`), filled by diameters
    drawn uniformly in the interval from the largest interval down; what one interval
    over- or under-fills is carried to the next, so the total matches the target to
    within part of one smallest particle.

    Parameters
    ----------
    grading : str, table or Grading
        See :func:`make_grading`.
    size : sequence of 2 or 3 floats
        Specimen size (width, height[, depth]), m; its length sets the dimension.
    fraction : float
        Target area (2D) or volume (3D) fraction in (0, 1).
    rng : numpy.random.Generator
        Source of every random choice.
    d_min : float
        Smallest diameter, m (default 2 mm, Sect. 2.2).
    d_max : float, optional
        Largest diameter, m; default the grading's own top size.
    bins : int
        Number of geometric size intervals.

    Returns
    -------
    ndarray, shape (n,)
        Diameters in m, sorted largest first.
    """
    dimension, measure_total = _specimen_measure(size)
    if not 0.0 < fraction < 1.0:
        raise InputError(f"fraction must be in (0, 1) (got {fraction!r})")
    _positive("d_min", d_min)
    curve = grading if isinstance(grading, Grading) else make_grading(grading, d_max)
    top = curve.d_max if d_max is None else min(float(d_max), curve.d_max)
    if top <= d_min:
        if d_max is not None and d_max > curve.d_max:
            # d_max above the curve's top is cut to it: name the top, not the cut value
            raise InputError(f"d_min must be < the grading's top size {curve.d_max} m, "
                             f"which caps d_max = {d_max} m (got {d_min})")
        raise InputError(f"d_max must be > d_min = {d_min} m (got {top})")
    if top > min(size):
        raise InputError(f"d_max must not exceed the smallest specimen side {min(size)} m "
                         f"(got {top})")
    if bins < 1:
        raise InputError(f"bins must be >= 1 (got {bins})")
    edges = np.geomspace(d_min, top, bins + 1)
    targets = sieve_fractions(curve, edges) * fraction * measure_total
    unit = np.pi / 4.0 if dimension == 2 else np.pi / 6.0  # measure = unit * D**dim
    diameters: list[float] = []
    carry = 0.0
    for index in range(bins - 1, -1, -1):
        low, high = edges[index], edges[index + 1]
        remaining = targets[index] + carry
        # Stop a bin when the next particle would overshoot by more than it undershoots.
        while remaining > 0.5 * unit * low**dimension:
            diameter = float(rng.uniform(low, high))
            diameters.append(diameter)
            remaining -= unit * diameter**dimension
        carry = remaining
    result = np.sort(np.asarray(diameters, dtype=np.float64))[::-1]
    return np.ascontiguousarray(result)


def measure(diameters: np.ndarray, dimension: int) -> np.ndarray:
    """Area (2D, m^2) or volume (3D, m^3) of circles/spheres of the given diameters."""
    diameters = np.asarray(diameters, dtype=np.float64)
    if dimension == 2:
        return np.pi / 4.0 * diameters**2
    return np.pi / 6.0 * diameters**3


def _specimen_measure(size: Sequence[float]) -> tuple[int, float]:
    values = np.asarray(size, dtype=np.float64)
    if values.ndim != 1 or values.size not in (2, 3) or not np.all(values > 0) \
            or not np.all(np.isfinite(values)):
        raise InputError(f"size must be 2 or 3 positive lengths in m (got {list(size)!r})")
    return int(values.size), float(np.prod(values))


def _positive(name: str, value: float | None) -> None:
    if value is None or not np.isfinite(value) or value <= 0:
        raise InputError(f"{name} must be > 0 m (got {value!r})")
