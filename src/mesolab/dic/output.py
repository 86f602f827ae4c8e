"""Files of a DIC run: ``dic_NNN.csv``, PNG maps, ``dic_NNN.npz`` and ``summary.json``."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from mesolab.dic.analysis import PairResult

CSV_COLUMNS = ("x", "y", "u", "v", "exx", "eyy", "exy", "quality")
MAP_FIELDS = ("u", "v", "exx", "eyy", "exy")
MAP_LABELS = {"u": "u (px)", "v": "v (px)", "exx": "exx (-)", "eyy": "eyy (-)",
              "exy": "exy (-)"}


def _atomic_write(path: Path, writer) -> None:
    """Write to a temporary name and rename, so a crash never leaves half a file."""
    temporary = path.with_name(path.name + ".part")
    writer(temporary)
    os.replace(temporary, path)


def field_columns(result: PairResult) -> dict[str, np.ndarray]:
    d, s = result.displacement, result.strain
    return {"x": d.x.ravel(), "y": d.y.ravel(), "u": d.u.ravel(), "v": d.v.ravel(),
            "exx": s.exx.ravel(), "eyy": s.eyy.ravel(), "exy": s.exy.ravel(),
            "quality": d.quality.ravel()}


def write_csv(path: Path, result: PairResult) -> None:
    """One row per point: x, y, u, v (px), exx, eyy, exy (-), quality; NaN = failed."""
    columns = field_columns(result)
    table = np.column_stack([columns[c] for c in CSV_COLUMNS])

    def writer(target):
        np.savetxt(target, table, delimiter=",", header=",".join(CSV_COLUMNS), comments="",
                   fmt=["%.1f", "%.1f", "%.6f", "%.6f", "%.7e", "%.7e", "%.7e", "%.6f"])
    _atomic_write(path, writer)


def write_npz(path: Path, result: PairResult) -> None:
    """All per-point arrays, flags and shape parameters included, on the (ny, nx) grid."""
    d, s = result.displacement, result.strain

    def writer(target):
        with open(target, "wb") as handle:
            np.savez_compressed(handle, x=d.grid.xs, y=d.grid.ys, u=d.u, v=d.v, exx=s.exx,
                                eyy=s.eyy, exy=s.exy, quality=d.quality, flags=d.flags,
                                iterations=d.iterations, parameters=d.parameters)
    _atomic_write(path, writer)


def write_maps(stem: Path, result: PairResult, background: np.ndarray | None = None) -> list[str]:
    """PNG map of each of u, v, exx, eyy, exy over the image, with a colour bar."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = result.displacement
    columns = field_columns(result)
    xs, ys = d.grid.xs, d.grid.ys
    step = d.grid.step
    extent = (xs[0] - step / 2, xs[-1] + step / 2, ys[-1] + step / 2, ys[0] - step / 2)
    names = []
    for name in MAP_FIELDS:
        values = columns[name].reshape(d.grid.shape)
        figure, axes = plt.subplots(figsize=(6.4, 4.8), dpi=100)
        if background is not None:
            axes.imshow(background, cmap="gray", interpolation="nearest")
        finite = values[np.isfinite(values)]
        if finite.size:
            low, high = np.percentile(finite, [1, 99])
            if high <= low:
                low, high = low - 1e-12, high + 1e-12
        else:
            low, high = -1.0, 1.0
        image = axes.imshow(np.ma.masked_invalid(values), extent=extent, cmap="jet",
                            vmin=low, vmax=high, alpha=0.75 if background is not None else 1.0,
                            interpolation="nearest")
        if background is not None:
            axes.set_xlim(0, background.shape[1])
            axes.set_ylim(background.shape[0], 0)
        axes.set_title(f"{stem.name}: {name} ({d.method}, subset {d.grid.subset} px, "
                       f"gauge {result.strain.gauge:.0f} px)", fontsize=9)
        axes.set_xlabel("x (px)")
        axes.set_ylabel("y (px)")
        figure.colorbar(image, ax=axes, label=MAP_LABELS[name])
        figure.tight_layout()
        target = stem.with_name(f"{stem.name}_{name}.png")
        _atomic_write(target, lambda t, fig=figure: fig.savefig(t, format="png"))
        plt.close(figure)
        names.append(target.name)
    return names


def image_record(result: PairResult, source: str, files: list[str]) -> dict:
    d, s = result.displacement, result.strain
    valid = d.valid()
    record = {"index": result.index, "image": source, "files": files,
              "points": int(d.flags.size), "valid_points": int(valid.sum()),
              "flags": d.flag_counts(), "seconds": round(result.seconds, 4),
              "points_per_second": round(d.flags.size / max(result.seconds, 1e-9), 1),
              "strain_gauge_px": s.gauge, "info": _jsonable(d.info)}
    for name, values in (("u", d.u), ("v", d.v), ("exx", s.exx), ("eyy", s.eyy), ("exy", s.exy)):
        finite = values[np.isfinite(values)]
        record[f"{name}_mean"] = float(finite.mean()) if finite.size else None
        record[f"{name}_std"] = float(finite.std()) if finite.size else None
    return record


def _jsonable(value):
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def write_summary(path: Path, summary: dict) -> None:
    text = json.dumps(_jsonable(summary), indent=2, allow_nan=False, default=str)
    _atomic_write(path, lambda t: Path(t).write_text(text + "\n"))
