import numpy as np
import pytest

from mesolab.errors import InputError
from mesolab.lattice.material import AGGREGATE, BOND, MATRIX, TABLE_COLUMNS, material_table
from mesolab.specimen.aggregates import generate_aggregates
from mesolab.specimen.phases import aggregate_of_nodes, assign_phases, phase_counts
from mesolab.specimen.presets import PRESET_NAMES, get_preset


def test_hand_built_phases_2d():
    centres = np.array([[0.0, 0.0], [0.01, 0.0]])
    diameters = np.array([0.004, 0.002])
    positions = np.array([[0.0, 0.0], [0.001, 0.0],      # 0, 1 in aggregate 0
                          [0.003, 0.0], [0.005, 0.0],    # 2, 3 matrix
                          [0.0095, 0.0],                 # 4 in aggregate 1
                          [0.002, 0.0]])                 # 5 on the boundary: matrix
    node_a = np.array([0, 1, 2, 4, 1, 0], dtype=np.int32)
    node_b = np.array([1, 2, 3, 1, 4, 5], dtype=np.int32)
    phase = assign_phases(positions, node_a, node_b, centres, diameters)
    assert phase.dtype == np.int8
    assert phase.tolist() == [AGGREGATE, BOND, MATRIX, BOND, BOND, BOND]


def test_3d_and_2d_aggregates_on_3d_positions():
    positions = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.003], [0.0, 0.0, 0.0015]])
    owner = aggregate_of_nodes(positions, np.array([[0.0, 0.0, 0.0]]), np.array([0.004]))
    assert owner.tolist() == [0, -1, 0]
    # 2D aggregates with a lattice stored as (N, 3), z ignored.
    owner = aggregate_of_nodes(positions, np.array([[0.0, 0.0]]), np.array([0.004]))
    assert owner.tolist() == [0, 0, 0]


def test_lookup_matches_brute_force():
    aggregates = generate_aggregates((0.06, 0.06), grading="fig5.17", fraction=0.5, seed=2)
    rng = np.random.default_rng(1)
    positions = rng.random((3000, 2)) * 0.06
    owner = aggregate_of_nodes(positions, aggregates.centres, aggregates.diameters)
    distance = np.linalg.norm(positions[:, None] - aggregates.centres[None], axis=2)
    inside = distance < aggregates.diameters / 2
    expected = np.where(inside.any(axis=1), inside.argmax(axis=1), -1)
    np.testing.assert_array_equal(owner, expected)
    # Points in aggregates ~ the area fraction.
    assert (owner >= 0).mean() == pytest.approx(aggregates.fraction, abs=0.04)
    node_a = rng.integers(0, 3000, 5000)
    node_b = rng.integers(0, 3000, 5000)
    counts = phase_counts(assign_phases(positions, node_a, node_b, aggregates.centres,
                                        aggregates.diameters))
    assert sum(counts.values()) == 5000


def test_bad_inputs():
    with pytest.raises(InputError, match="node_a"):
        assign_phases(np.zeros((2, 2)), np.array([0, 5]), np.array([1, 1]),
                      np.zeros((1, 2)), np.array([0.01]))
    with pytest.raises(InputError, match="diameters"):
        aggregate_of_nodes(np.zeros((2, 2)), np.zeros((2, 2)), np.array([0.01]))


def test_presets_values_from_tables():
    three = get_preset("three-phase")
    assert set(three.phases) == {"matrix", "aggregate", "bond"}
    bond = three.phases["bond"]
    assert (bond.k_l, bond.p, bond.p_compression, bond.eps_min, bond.young) == \
        (0.07, 0.6, 0.2, 0.0005, 14e9)
    assert three.phases["aggregate"].young == 60e9
    assert get_preset("table-5.5").phases["bond"].p_compression is None
    one = get_preset("one-phase").phases["matrix"]
    assert one.k_b == pytest.approx(0.06) and one.p_compression * one.k_l == pytest.approx(0.02)
    assert get_preset("two-phase").aggregates.fraction == 0.5
    assert "bond" not in get_preset("two-phase").phases
    for name in PRESET_NAMES:
        table = material_table(get_preset(name).materials_by_id())
        assert table.shape == (3, len(TABLE_COLUMNS))
    table = material_table(three.materials_by_id())
    assert table[MATRIX, 0] == 0.1 and table[AGGREGATE, 0] == 0.3 and table[BOND, 0] == 0.07
    with pytest.raises(InputError, match="preset"):
        get_preset("four-phase")
