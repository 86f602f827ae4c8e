"""Output files of a DEM run: VTK snapshots (meshio), CSV curves and PNG plots."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from mesolab.dem.state import SphereState
from mesolab.record.files import write_csv


def write_snapshot(path: Path, state: SphereState) -> None:
    """``spheres_NNNNNN.vtu``: sphere centres as VTK vertices with point data ``radius``
    [m], ``velocity`` [m/s] (3 components) and ``force_magnitude`` [N] (ParaView: glyph
    by radius). Written to a temporary name and renamed."""
    import meshio

    path = Path(path)
    count = state.count
    mesh = meshio.Mesh(points=state.position.copy(),
                       cells=[("vertex", np.arange(count, dtype=np.int64).reshape(-1, 1))],
                       point_data={"radius": state.radius.copy(),
                                   "velocity": state.velocity.copy(),
                                   "force_magnitude": np.linalg.norm(state.force, axis=1)})
    temporary = path.with_name(f".{path.stem}.tmp.vtu")
    meshio.write(temporary, mesh, file_format="vtu")
    os.replace(temporary, path)


#: columns written as integers (counts and sphere numbers)
INTEGER_COLUMNS = ("contacts", "broken_bonds", "sphere_i", "sphere_j")


def write_rows(path: Path, header: tuple[str, ...], rows: np.ndarray) -> None:
    """A CSV table with every float written exactly (17 significant digits)."""
    formatted = [[str(int(value)) if column == 0 or header[column] in INTEGER_COLUMNS
                  else repr(float(value)) for column, value in enumerate(row)] for row in rows]
    write_csv(path, header, formatted)


def plot_deposition(path: Path, rows: np.ndarray, title: str) -> None:
    """Kinetic energy (log scale) and packing height against time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (energy, height) = plt.subplots(2, 1, figsize=(6, 5.5), dpi=120, sharex=True)
    if len(rows):
        energy.semilogy(rows[:, 1], np.maximum(rows[:, 2], 1e-300), color="tab:red")
        height.plot(rows[:, 1], rows[:, 3] * 1e3, color="tab:blue")
    energy.set_ylabel("kinetic energy [J]")
    height.set_ylabel("packing height [mm]")
    height.set_xlabel("time [s]")
    energy.set_title(title)
    for axes in (energy, height):
        axes.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)
