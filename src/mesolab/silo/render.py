"""Pictures of silo flow: tracer-layer patterns, flow-rate and density maps, GIFs.

The thesis shows flow patterns with horizontal layers of alternating shade and, beside
them, "the amount of particles moving through each cell (darker regions denote greater
numbers of flowing particles)" (Sect. A.3); for the lattice gas, darker is denser
(Sect. A.5). 3D grids are shown by their vertical mid-section (x-z plane) or by a
horizontal section.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

SOLID = (120, 120, 128)
EMPTY = (255, 255, 255)
LAYERS = ((196, 150, 84), (92, 62, 30))  # light and dark sand


def section(array: np.ndarray, plane: str = "vertical", height_index: int | None = None):
    """2D view of a grid array: itself in 2D; in 3D the vertical mid-section (x-z) or the
    horizontal section at ``height_index``."""
    if array.ndim == 2:
        return array
    if plane == "vertical":
        return array[:, array.shape[1] // 2, :]
    return array[height_index if height_index is not None else array.shape[0] // 2]


def _to_image(rgb: np.ndarray, hexagonal: bool, target: int = 640) -> Image.Image:
    """Row 0 at the bottom; hexagonal odd rows shifted half a cell; integer upscaling."""
    rows, columns = rgb.shape[:2]
    scale = max(1, target // max(rows, columns))
    if hexagonal:
        scale = max(2, scale + scale % 2)
        wide = np.repeat(np.repeat(rgb, scale, axis=0), scale, axis=1)
        shifted = np.full((wide.shape[0], wide.shape[1] + scale // 2, 3), 255, np.uint8)
        for r in range(rows):
            shift = scale // 2 if r % 2 else 0
            shifted[r * scale:(r + 1) * scale, shift:shift + wide.shape[1]] = \
                wide[r * scale:(r + 1) * scale]
        wide = shifted
    else:
        wide = np.repeat(np.repeat(rgb, scale, axis=0), scale, axis=1)
    return Image.fromarray(np.ascontiguousarray(wide[::-1]), mode="RGB")


def pattern_rgb(state: np.ndarray) -> np.ndarray:
    """RGB of a void-automaton state: walls grey, voids white, tracer layers alternating."""
    rgb = np.empty(state.shape + (3,), np.uint8)
    rgb[...] = EMPTY
    rgb[state < 0] = SOLID
    filled = state > 0
    dark = filled & (state % 2 == 0)
    rgb[filled & ~dark] = LAYERS[0]
    rgb[dark] = LAYERS[1]
    return rgb


def map_rgb(values: np.ndarray, solid: np.ndarray, logarithmic: bool = True,
            top: float | None = None) -> np.ndarray:
    """Grey-scale map, darker = larger (black at ``top``, default the maximum); solid
    cells in the wall colour."""
    values = np.asarray(values, dtype=np.float64)
    scaled = np.log1p(np.maximum(values, 0.0)) if logarithmic else np.maximum(values, 0.0)
    if top is None:
        top = scaled[~solid].max() if np.any(~solid) else 0.0
    scaled = np.minimum(scaled, top)
    level = 255.0 - 255.0 * (scaled / top if top > 0 else scaled)
    rgb = np.repeat(np.clip(level, 0, 255).astype(np.uint8)[..., None], 3, axis=-1)
    rgb[solid] = SOLID
    return rgb


def save_pattern(path: Path, state: np.ndarray, hexagonal: bool = False, **view) -> None:
    """PNG of the tracer-layer flow pattern."""
    _to_image(pattern_rgb(section(state, **view)), hexagonal).save(path)


def save_map(path: Path, values: np.ndarray, solid: np.ndarray, hexagonal: bool = False,
             logarithmic: bool = True, top: float | None = None, **view) -> None:
    """PNG of a flow-rate or density map (darker = more)."""
    rgb = map_rgb(section(values, **view), section(solid, **view), logarithmic, top)
    _to_image(rgb, hexagonal).save(path)


def save_gif(path: Path, frames: list[np.ndarray], hexagonal: bool = False,
             duration_ms: int = 80) -> None:
    """Animated GIF from a list of RGB frames (Pillow)."""
    if not frames:
        return
    images = [_to_image(frame, hexagonal, target=360).convert(
        "P", palette=Image.Palette.ADAPTIVE, colors=64) for frame in frames]
    images[0].save(path, save_all=True, append_images=images[1:], duration=duration_ms,
                   loop=0, optimize=False)


def save_discharge_plot(path: Path, steps: np.ndarray, discharged: np.ndarray,
                        in_silo: np.ndarray, title: str = "") -> None:
    """Cumulative discharge and flow rate against step (Fig. A.13)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (top, bottom) = plt.subplots(2, 1, figsize=(6, 5), sharex=True)
    top.plot(steps, discharged, label="discharged")
    top.plot(steps, in_silo, label="in silo")
    top.set_ylabel("particles")
    top.legend()
    if len(steps) > 1:
        rate = np.diff(discharged) / np.maximum(np.diff(steps), 1)
        bottom.plot(steps[1:], rate)
    bottom.set_xlabel("step")
    bottom.set_ylabel("flow rate (particles / step)")
    if title:
        top.set_title(title)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
