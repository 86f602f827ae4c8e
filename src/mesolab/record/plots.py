"""PNG figures: stress-strain curves (any run) and the crack pattern of a lattice run."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

PHASE_COLOURS = ("0.75", "#8c6d31", "#d6a21e", "0.5", "0.4")


def plot_curve(path: Path, strain, stress, title: str, xlabel: str = "strain [-]",
               ylabel: str = "stress [MPa]", scale: float = 1e-6) -> None:
    """Stress-strain (or force-deflection) curve."""
    plot_curves(path, strain, {None: stress}, title, xlabel, ylabel, scale)


def plot_curves(path: Path, x, curves: dict, title: str, xlabel: str, ylabel: str,
                scale: float = 1.0, reference: tuple[str, float] | None = None,
                zero_line: bool = True) -> None:
    """Several curves against one abscissa, ``{label: values}`` (label None: one
    unlabelled curve), each scaled by ``scale``; ``reference = (label, value)`` draws a
    dashed horizontal line at ``value * scale``."""
    figure, axes = plt.subplots(figsize=(6, 4.2), dpi=120)
    single = len(curves) == 1
    for label, values in curves.items():
        axes.plot(np.asarray(x), np.asarray(values) * scale, lw=1.4 if single else 1.2,
                  label=label, **({"color": "tab:blue"} if single and reference is None
                                  else {}))
    if reference is not None:
        axes.axhline(reference[1] * scale, color="tab:red", lw=1.0, ls="--",
                     label=reference[0])
    axes.set_xlabel(xlabel)
    axes.set_ylabel(ylabel)
    axes.set_title(title)
    axes.grid(alpha=0.3)
    if zero_line:
        axes.axhline(0, color="0.3", lw=0.6)
    if any(label is not None for label in curves) or reference is not None:
        axes.legend()
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)


def plot_cracks(path: Path, position: np.ndarray, node_a, node_b, phase, alive,
                broken_step, title: str) -> None:
    """Specimen with its phases and removed beams (2D: the lattice; 3D: projections)."""
    broken = ~np.asarray(alive)
    if position.shape[1] == 2:
        # the figure takes the specimen's shape (a 3.5:1 bending beam in a square
        # figure was a strip in white space); the title and labels need ~1.3 in
        width, height = np.ptp(position, axis=0)
        aspect = height / width if width > 0 else 1.0
        figure, axes = plt.subplots(figsize=(8, min(8.0, max(2.5, 7 * aspect + 1.3))),
                                    dpi=130, layout="constrained")
        segments = np.stack((position[node_a], position[node_b]), axis=1)
        colours = np.array([PHASE_COLOURS[min(p, len(PHASE_COLOURS) - 1)] for p in range(5)])
        live = ~broken
        axes.add_collection(LineCollection(segments[live], colors=colours[phase[live]],
                                           linewidths=0.25))
        if broken.any():
            axes.add_collection(LineCollection(segments[broken], colors="red",
                                               linewidths=1.2))
        axes.set_aspect("equal")
        axes.autoscale()
        axes.set_xlabel("x [m]")
        axes.set_ylabel("y [m]")
        axes.set_title(f"{title}\n{int(broken.sum())} removed beams (red)")
    else:
        figure, all_axes = plt.subplots(1, 3, figsize=(14, 4.8), dpi=120,
                                        layout="constrained")
        centre = 0.5 * (position[node_a] + position[node_b])
        lower, upper = position.min(axis=0), position.max(axis=0)
        for axes, (i, j) in zip(all_axes, ((0, 1), (0, 2), (1, 2)), strict=True):
            axes.set_xlim(lower[i], upper[i])
            axes.set_ylim(lower[j], upper[j])
            if broken.any():
                points = axes.scatter(centre[broken, i], centre[broken, j], s=2,
                                      c=broken_step[broken], cmap="inferno_r")
            axes.set_aspect("equal")
            axes.set_xlabel(f"{'xyz'[i]} [m]")
            axes.set_ylabel(f"{'xyz'[j]} [m]")
        if broken.any():
            figure.colorbar(points, ax=all_axes, label="step of removal", shrink=0.8)
        figure.suptitle(f"{title}: {int(broken.sum())} removed beams, projected")
    figure.savefig(path)
    plt.close(figure)
