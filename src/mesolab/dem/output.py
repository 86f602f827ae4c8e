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


def contact_network(state: SphereState) -> dict[str, np.ndarray]:
    """The pairs that carry force (touching or bonded) and their forces.

    Returns
    -------
    dict
        ``pair`` (k, 2) int: sphere numbers; ``normal_force`` (k,) [N], positive in
        compression and negative in tension (a bond pulled apart); ``tangential_force``
        (k,) [N], the magnitude of the shear part; ``bonded`` (k,) bool. From the last
        force evaluation (``state.contact_force`` is the force on the first sphere).
    """
    active = (state.contact_overlap > 0.0) | state.bonded
    pair = state.pair[active].astype(np.int64)
    force = state.contact_force[active]
    branch = state.position[pair[:, 1]] - state.position[pair[:, 0]]
    normal = branch / np.linalg.norm(branch, axis=1)[:, None]
    along = np.einsum("ij,ij->i", force, normal)
    # compression pushes the first sphere away from the second: along -n
    return {"pair": pair, "normal_force": -along,
            "tangential_force": np.linalg.norm(force - along[:, None] * normal, axis=1),
            "bonded": state.bonded[active].copy()}


def write_contacts(path: Path, state: SphereState) -> None:
    """``contacts_NNNNNN.vtu``: the contact network as VTK lines between sphere centres
    with cell data ``normal_force`` [N] (+ compression, - tension),
    ``tangential_force`` [N] and ``bonded`` (1/0): in ParaView, colour by
    ``normal_force`` and use a Tube filter for the force chains of Figs. B.3 b and B.4 b.
    Written to a temporary name and renamed."""
    import meshio

    path = Path(path)
    network = contact_network(state)
    mesh = meshio.Mesh(points=state.position.copy(), cells=[("line", network["pair"])],
                       cell_data={"normal_force": [network["normal_force"]],
                                  "tangential_force": [network["tangential_force"]],
                                  "bonded": [network["bonded"].astype(np.int32)]})
    temporary = path.with_name(f".{path.stem}.tmp.vtu")
    meshio.write(temporary, mesh, file_format="vtu")
    os.replace(temporary, path)


def plot_force_network(path: Path, state: SphereState, title: str) -> None:
    """Force chains seen along y (the x-z plane): one line per force-carrying pair,
    red in compression and blue in tension (as Fig. B.4 b), its width proportional to
    the normal force."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    network = contact_network(state)
    force = network["normal_force"]
    ends = state.position[network["pair"]][:, :, [0, 2]] * 1e3        # (k, 2, 2), mm
    largest = float(np.abs(force).max()) if force.size else 0.0
    width = 0.2 + 2.8 * np.abs(force) / largest if largest > 0 else np.full(force.shape, 0.2)
    colour = np.where(force[:, None] >= 0.0, [[0.8, 0.1, 0.1, 0.9]], [[0.1, 0.2, 0.85, 0.9]])
    low, high = state.position.min(axis=0) * 1e3, state.position.max(axis=0) * 1e3
    figure, axes = plt.subplots(figsize=(7.0, max(2.5, 7.0 * (high[2] - low[2]) /
                                                  max(high[0] - low[0], 1e-9) + 1.0)),
                                dpi=120)
    axes.add_collection(LineCollection(ends, linewidths=width, colors=colour))
    axes.set_xlim(low[0] - 1.0, high[0] + 1.0)
    axes.set_ylim(low[2] - 1.0, high[2] + 1.0)
    axes.set_aspect("equal")
    axes.set_xlabel("x [mm]")
    axes.set_ylabel("z [mm]")
    compression = float(force.max()) if force.size else 0.0
    tension = float(-force.min()) if force.size else 0.0
    axes.set_title(f"{title}\nred: compression (max {max(compression, 0.0):.3g} N), "
                   f"blue: tension (max {max(tension, 0.0):.3g} N)", fontsize=9)
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)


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
