"""VTK snapshots of a lattice for ParaView (beams as lines).

Each ``lattice_NNNNNN.vtu`` holds every beam of the specimen as a line cell with the
cell data ``strain`` (at removal for broken beams), ``phase`` and ``broken`` (0/1), and
the point data ``displacement`` (from the initial position), m.
"""

from __future__ import annotations

from pathlib import Path

import meshio
import numpy as np


def write_snapshot(path: Path, position: np.ndarray, initial_position: np.ndarray,
                   node_a: np.ndarray, node_b: np.ndarray, strain: np.ndarray,
                   phase: np.ndarray, alive: np.ndarray) -> None:
    """Write one lattice snapshot as VTK XML unstructured grid (binary, compressed)."""
    points = np.zeros((len(position), 3))
    points[:, : position.shape[1]] = position
    displacement = np.zeros_like(points)
    displacement[:, : position.shape[1]] = position - initial_position
    mesh = meshio.Mesh(
        points,
        [("line", np.column_stack((node_a, node_b)).astype(np.int64))],
        point_data={"displacement": displacement},
        cell_data={"strain": [strain.astype(np.float64)],
                   "phase": [phase.astype(np.int32)],
                   "broken": [(~alive).astype(np.int32)]},
    )
    path = Path(path)
    temporary = path.with_name(f".{path.stem}.tmp.vtu")
    meshio.write(temporary, mesh, file_format="vtu")
    temporary.replace(path)
