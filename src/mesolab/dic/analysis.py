"""Image pairs and sequences: settings, correlation, strain and accumulation.

:func:`analyse_sequence` correlates a reference with many deformed images, either each
against the reference (``mode="reference"``, the previous result seeding the next) or
incrementally image to image (``mode="incremental"``), accumulating the displacement
of the reference points: ``u_k(X) = u_{k-1}(X) + du_k(X + u_{k-1}(X))``, with the
increment interpolated bilinearly on its grid (NaN stays NaN).
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Iterator
from dataclasses import asdict, dataclass

import numpy as np
from scipy.interpolate import RegularGridInterpolator

from mesolab.dic import flags as flag_codes
from mesolab.dic.correlate import CRITERIA, INTERPOLATIONS, check_search, correlate_thesis
from mesolab.dic.grid import DisplacementField, Grid, check_step, check_subset, make_grid
from mesolab.dic.icgn import PreparedReference, correlate_icgn
from mesolab.dic.images import CHANNELS
from mesolab.dic.strain import MEASURES, StrainField, compute_strain
from mesolab.errors import InputError

METHODS = ("icgn", "thesis")
MODES = ("reference", "incremental")


@dataclass
class Settings:
    """Everything that defines a DIC run (echoed into ``summary.json``).

    subset, step, search in px; window in grid points; roi = (x0, y0, x1, y1) px or None.
    """

    subset: int = 31
    step: int = 10
    method: str = "icgn"
    criterion: str = "pearson"
    interpolation: str = "sinc256"
    channel: str = "luminance"
    roi: tuple[int, int, int, int] | None = None
    search: int = 8
    window: int = 5
    strain: str = "small"
    mode: str = "reference"
    min_quality: float | None = None

    def validate(self) -> Settings:
        """Raise InputError naming the first bad setting; return self."""
        check_subset(self.subset)
        check_step(self.step)
        check_search(self.search)
        for name, value, allowed in (("--method", self.method, METHODS),
                                     ("--criterion", self.criterion, tuple(CRITERIA)),
                                     ("--interpolation", self.interpolation, tuple(INTERPOLATIONS)),
                                     ("--channel", self.channel, CHANNELS),
                                     ("--strain", self.strain, MEASURES),
                                     ("--mode", self.mode, MODES)):
            if value not in allowed:
                raise InputError(f"{name} must be one of {', '.join(allowed)} (got {value!r})")
        if isinstance(self.window, bool) or not isinstance(self.window, (int, np.integer)) \
                or self.window < 3 or self.window % 2 == 0:
            raise InputError(f"--window must be an odd integer >= 3 grid points (got {self.window})")
        if self.min_quality is not None and not -1.0 <= self.min_quality <= 1.0:
            raise InputError(f"--min-quality must be in [-1, 1] (got {self.min_quality})")
        return self

    @property
    def quality_threshold(self) -> float:
        if self.min_quality is not None:
            return float(self.min_quality)
        return 0.9 if self.method == "icgn" else 0.5

    def as_dict(self) -> dict:
        """The settings as summary.json records them: ``criterion`` and
        ``interpolation`` are null for IC-GN, which uses neither (ZNSSD, bicubic
        B-spline)."""
        data = asdict(self)
        data["roi"] = list(self.roi) if self.roi is not None else None
        data["min_quality"] = self.quality_threshold
        if self.method != "thesis":
            data["criterion"] = data["interpolation"] = None
        return data


@dataclass
class PairResult:
    """Displacements and strains of one deformed image, with timings in s."""

    index: int
    displacement: DisplacementField
    strain: StrainField
    seconds: float


def correlate(reference, deformed, grid: Grid, settings: Settings,
              guess: np.ndarray | None = None) -> DisplacementField:
    """Run the chosen method on one pair (reference may be a PreparedReference)."""
    if settings.method == "icgn":
        return correlate_icgn(reference, deformed, grid, search=settings.search, guess=guess,
                              min_quality=settings.quality_threshold)
    image = reference.image if isinstance(reference, PreparedReference) else reference
    return correlate_thesis(image, deformed, grid, criterion=settings.criterion,
                            interpolation=settings.interpolation, search=settings.search,
                            guess=None if guess is None else guess[..., [0, 3]],
                            min_quality=settings.quality_threshold)


def analyse_pair(reference: np.ndarray, deformed: np.ndarray, settings: Settings) -> PairResult:
    """Displacement and strain fields of one image pair (grey arrays)."""
    return next(iter(analyse_sequence(reference, [deformed], settings)))


def _accumulate(total: DisplacementField, increment: DisplacementField) -> DisplacementField:
    grid = total.grid
    points = np.column_stack([(total.y + total.v).ravel(), (total.x + total.u).ravel()])
    ok = np.isfinite(points).all(axis=1)
    du = np.full(points.shape[0], np.nan)
    dv = np.full(points.shape[0], np.nan)
    for values, out in ((increment.u, du), (increment.v, dv)):
        interpolator = RegularGridInterpolator((grid.ys.astype(float), grid.xs.astype(float)),
                                               values, bounds_error=False, fill_value=np.nan)
        out[ok] = interpolator(points[ok])
    u = total.u + du.reshape(grid.shape)
    v = total.v + dv.reshape(grid.shape)
    point_flags = increment.flags.copy()
    point_flags[(point_flags == flag_codes.OK) & ~(np.isfinite(u) & np.isfinite(v))] = \
        flag_codes.NO_GUESS
    point_flags[total.flags != flag_codes.OK] = total.flags[total.flags != flag_codes.OK]
    bad = point_flags != flag_codes.OK
    u[bad] = np.nan
    v[bad] = np.nan
    parameters = np.full(grid.shape + (6,), np.nan)
    parameters[..., 0], parameters[..., 3] = u, v
    return DisplacementField(grid=grid, u=u, v=v, parameters=parameters,
                             quality=increment.quality, flags=point_flags,
                             iterations=increment.iterations, method=increment.method,
                             info=dict(increment.info, accumulated=True))


def analyse_sequence(reference: np.ndarray, deformed: Iterable[np.ndarray],
                     settings: Settings) -> Iterator[PairResult]:
    """Yield a :class:`PairResult` per deformed image (numbered from 1), as it is done.

    Parameters
    ----------
    reference : (H, W) grey array
    deformed : iterable of (H, W) grey arrays (read lazily if it is a generator)
    settings : Settings
    """
    settings.validate()
    reference = np.ascontiguousarray(reference, dtype=np.float64)
    grid = make_grid(reference.shape, settings.subset, settings.step, settings.roi)
    prepared = PreparedReference(reference) if settings.method == "icgn" else reference
    base = prepared
    previous: DisplacementField | None = None
    total: DisplacementField | None = None
    for index, image in enumerate(deformed, start=1):
        start = time.perf_counter()
        image = np.ascontiguousarray(image, dtype=np.float64)
        if image.shape != reference.shape:
            raise InputError(f"deformed image {index} must have the reference's size "
                             f"{reference.shape[1]}x{reference.shape[0]} px (got "
                             f"{image.shape[1]}x{image.shape[0]})")
        if settings.mode == "reference":
            # The previous image's result seeds this one (NaN points fall back to seeds).
            guess = previous.parameters if previous is not None else None
            field = correlate(base, image, grid, settings, guess)
            previous = field
        else:
            increment = correlate(base, image, grid, settings)
            field = increment if total is None else _accumulate(total, increment)
            total = field
            base = PreparedReference(image) if settings.method == "icgn" else image
        strain = compute_strain(field.u, field.v, settings.step, settings.subset,
                                settings.window, settings.strain)
        yield PairResult(index=index, displacement=field, strain=strain,
                         seconds=time.perf_counter() - start)
