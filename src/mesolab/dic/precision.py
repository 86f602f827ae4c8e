"""Precision studies on synthetic images (Kozicki 2007, Sect. 3.3, Figs. 3.7-3.9).

* :func:`translation_study`: bias (mean error) and noise (standard deviation) of known
  sub-pixel translations for IC-GN and the thesis method with each interpolation, with a
  plot of error against the sub-pixel shift (the interpolation bias is periodic in it).
* :func:`precision_study`: standard deviation of the measured strain against the subset
  size for criterion x interpolation x channel (Fig. 3.7), for a zero strain (two
  "subsequent images" with independent sensor noise, Fig. 3.8) or for 300 px stripes
  stretched to 301 px (strain 0 / 0.0033, Fig. 3.9).

Both write a CSV and a PNG into ``out`` and return the rows.
"""

from __future__ import annotations

import csv
import itertools
from pathlib import Path

import numpy as np

from mesolab.dic import synthetic
from mesolab.dic.correlate import correlate_thesis
from mesolab.dic.grid import make_grid
from mesolab.dic.icgn import correlate_icgn
from mesolab.dic.images import to_channel
from mesolab.dic.strain import compute_strain
from mesolab.errors import InputError


def _write_csv(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def translation_study(out: str | Path, shifts=None, size: int = 160, subset: int = 31,
                      step: int = 8, speckle: float = 4.0, noise: float = 0.0,
                      seed: int = 0) -> list[dict]:
    """Errors of Fourier-shifted speckle (shift s along x and s/2 along y), per method.

    Writes ``translation.csv`` (method, shift, bias_u, noise_u, bias_v, noise_v in px)
    and ``translation.png`` (bias of u against the sub-pixel shift, noise as error bars).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    shifts = np.round(np.arange(0.0, 1.0001, 0.1), 4) if shifts is None else np.asarray(shifts)
    pattern = synthetic.SpecklePattern((size, size), size=speckle, seed=seed)
    reference = synthetic.render(pattern, (size, size))
    margin = 10
    grid = make_grid(reference.shape, subset, step,
                     roi=(margin, margin, size - margin, size - margin))
    methods = {
        "icgn": lambda r, d: correlate_icgn(r, d, grid),
        "thesis-pearson-sinc256": lambda r, d: correlate_thesis(r, d, grid, "pearson", "sinc256"),
        "thesis-pearson-spline36": lambda r, d: correlate_thesis(r, d, grid, "pearson", "spline36"),
    }
    rows = []
    for k, shift in enumerate(shifts):
        deformed = synthetic.fourier_shift(reference, shift, 0.5 * shift)
        ref_image = reference
        if noise > 0:
            ref_image = synthetic.add_noise(reference, noise, seed=seed + 2 * k + 1)
            deformed = synthetic.add_noise(deformed, noise, seed=seed + 2 * k + 2)
        for name, run in methods.items():
            result = run(ref_image, deformed)
            ok = result.valid()
            eu = result.u[ok] - shift
            ev = result.v[ok] - 0.5 * shift
            rows.append({"method": name, "shift": float(shift), "bias_u": float(eu.mean()),
                         "noise_u": float(eu.std()), "bias_v": float(ev.mean()),
                         "noise_v": float(ev.std()), "good_fraction": float(ok.mean())})
    _write_csv(out / "translation.csv", rows)
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(7, 4.5), dpi=100)
    for name in methods:
        mine = [r for r in rows if r["method"] == name]
        axes.errorbar([r["shift"] for r in mine], [r["bias_u"] for r in mine],
                      yerr=[r["noise_u"] for r in mine], marker="o", capsize=3, label=name)
    axes.axhline(0.0, color="k", lw=0.5)
    axes.set_xlabel("imposed sub-pixel shift (px)")
    axes.set_ylabel("error of u (px): mean, bars = std")
    axes.set_title(f"Sub-pixel translation, {speckle:g} px speckle, subset {subset} px, "
                   f"noise {noise:g}", fontsize=9)
    axes.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(out / "translation.png")
    plt.close(figure)
    return rows


def _pair(case: str, pattern_name: str, shape, noise: float, seed: int):
    """Reference and deformed RGB images and the exact exx at the grid columns."""
    if pattern_name == "speckle":
        pattern = synthetic.SpecklePattern(shape, size=4.0, seed=seed)
    elif pattern_name in ("grain1", "grain3"):
        pattern = synthetic.GrainPattern(shape, grain=int(pattern_name[-1]), seed=seed)
    else:
        raise InputError(f"pattern must be speckle, grain1 or grain3 (got {pattern_name!r})")
    supersample = 4 if pattern_name == "speckle" else 8
    grey = synthetic.render(pattern, shape, supersample=supersample)
    if case == "zero":
        deformed, exact = grey, (lambda x: np.zeros_like(x, dtype=float))
    elif case == "stripes":
        deformed = synthetic.render(pattern, shape, synthetic.stripes(), supersample=supersample)
        exact = synthetic.stripes_strain
    else:
        raise InputError(f"case must be zero or stripes (got {case!r})")
    return (synthetic.colour_speckle(grey, noise, seed + 1),
            synthetic.colour_speckle(deformed, noise, seed + 2), exact)


def precision_study(out: str | Path, subsets=(21, 41, 61), criteria=("pearson", "r1"),
                    interpolations=("sinc256", "spline36"), channels=("luminance",),
                    case: str = "zero", pattern: str = "speckle", shape=(200, 700),
                    step: int = 10, window: int = 3, noise: float = 2.0,
                    seed: int = 0) -> list[dict]:
    """Standard deviation of exx against subset size (Figs. 3.7-3.9), thesis method.

    Parameters
    ----------
    out : folder for ``precision_<case>.csv`` and ``precision_<case>.png``.
    subsets : subset sizes (odd, px).
    criteria, interpolations, channels : the combinations of Fig. 3.7.
    case : "zero" (no deformation, independent noise per image) or "stripes"
        (300 px stripes stretched to 301 px: exx alternates 0.0033 / 0).
    pattern : "grain1", "grain3" (Fig. 3.6 d, b) or "speckle" (4 px Gaussian dots).
    noise : sensor noise per colour channel (grey levels).

    Returns
    -------
    rows with criterion, interpolation, channel, subset, gauge (px), std_exx, mean_error.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    reference_rgb, deformed_rgb, exact = _pair(case, pattern, tuple(shape), noise, seed)
    rows = []
    for channel in channels:
        reference = to_channel(reference_rgb, channel)
        deformed = to_channel(deformed_rgb, channel)
        for criterion, interpolation in itertools.product(criteria, interpolations):
            for subset in subsets:
                margin = 12
                grid = make_grid(reference.shape, subset, step,
                                 roi=(margin, margin, shape[1] - margin, shape[0] - margin))
                result = correlate_thesis(reference, deformed, grid, criterion, interpolation)
                strain = compute_strain(result.u, result.v, step, subset, window)
                error = strain.exx - exact(grid.xs.astype(float))[None, :]
                rows.append({"case": case, "pattern": pattern, "channel": channel,
                             "criterion": criterion, "interpolation": interpolation,
                             "subset": int(subset), "gauge": strain.gauge,
                             "std_exx": float(np.nanstd(error)),
                             "mean_error": float(np.nanmean(error)),
                             "good_fraction": float(result.valid().mean())})
    _write_csv(out / f"precision_{case}.csv", rows)
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(7, 4.5), dpi=100)
    for key, group in itertools.groupby(rows, key=lambda r: (r["channel"], r["criterion"],
                                                             r["interpolation"])):
        group = list(group)
        axes.plot([r["subset"] for r in group], [r["std_exx"] for r in group], marker="o",
                  label="/".join(key))
    axes.set_xlabel("pixel subset size (px)")
    axes.set_ylabel("standard deviation of exx (-)")
    axes.set_yscale("log")
    axes.set_title(f"DIC precision, {case} strain, {pattern} pattern, noise {noise:g}",
                   fontsize=9)
    axes.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(out / f"precision_{case}.png")
    plt.close(figure)
    return rows
