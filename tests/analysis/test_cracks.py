import numpy as np
import pytest

from mesolab.analysis.cracks import crack_spread
from mesolab.errors import InputError
from mesolab.record.vtk import write_snapshot

SIDE, NOTCH, CELL = 0.02, 0.004, 0.001


def _square_lattice():
    """Nodes every CELL on a SIDE square and the vertical beams between them."""
    count = int(round(SIDE / CELL)) + 1
    x, y = np.meshgrid(np.arange(count) * CELL, np.arange(count) * CELL, indexing="ij")
    position = np.column_stack((x.ravel(), y.ravel()))
    index = np.arange(count * count).reshape(count, count)
    node_a, node_b = index[:, :-1].ravel(), index[:, 1:].ravel()
    return position, node_a, node_b


def _write(path, position, node_a, node_b, alive):
    strain = np.zeros(len(node_a))
    write_snapshot(path, position, position, node_a, node_b, strain,
                   np.zeros(len(node_a), np.int8), alive)


def test_the_snapshot_of_the_highest_step_is_read_past_six_digits(tmp_path):
    position, node_a, node_b = _square_lattice()
    centre = 0.5 * (position[node_a] + position[node_b])
    # a straight crack from the left notch tip along y = SIDE / 2
    crack = (np.abs(centre[:, 1] - SIDE / 2) < 0.6 * CELL) & (centre[:, 0] >= NOTCH) \
        & (centre[:, 0] <= 0.012)
    _write(tmp_path / "lattice_999999.vtu", position, node_a, node_b,
           np.ones(len(node_a), bool))
    _write(tmp_path / "lattice_1000000.vtu", position, node_a, node_b, ~crack)
    result = crack_spread(tmp_path, SIDE, NOTCH, CELL)
    # before: sorted by name, lattice_999999 (no crack) was taken as the last snapshot
    assert result["broken"] == crack.sum() > 0
    assert result["macro"] == crack.sum()
    assert result["angle_left"] == pytest.approx(0.0, abs=1e-9)


def test_a_folder_without_snapshots_is_one_input_error(tmp_path):
    # before: IndexError: list index out of range
    with pytest.raises(InputError, match="no lattice_<step>.vtu snapshot"):
        crack_spread(tmp_path, SIDE, NOTCH, CELL)
