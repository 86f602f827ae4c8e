"""The lattice gas (Sect. A.4): collision table, conservation, reproducibility."""

from __future__ import annotations

import numpy as np
import pytest

from mesolab.errors import InputError
from mesolab.silo.lattice_gas import VELOCITY_X, VELOCITY_Y, LatticeGas, collision_table


def box(rows=30, columns=24):
    kind = np.ones((rows, columns), np.int8)
    kind[2:-2, 2:-2] = 0
    return kind


def test_collision_table_groups_masks_by_mass_and_momentum():
    popcount, start, count, masks, count_start = collision_table()
    assert count.sum() == 4096 and sorted(masks.tolist()) == list(range(4096))
    bits = (masks[:, None] >> np.arange(12)) & 1
    for index in np.flatnonzero(count > 1)[:200]:
        group = bits[start[index]:start[index] + count[index]]
        assert len(set(group.sum(axis=1))) == 1
        assert len(set((group @ VELOCITY_X).tolist())) == 1
        assert len(set((group @ VELOCITY_Y).tolist())) == 1
    np.testing.assert_array_equal(np.diff(count_start), [1, 12, 66, 220, 495, 792, 924, 792,
                                                         495, 220, 66, 12, 1])


def test_collisions_conserve_mass_and_momentum_when_p_and_q_are_zero():
    gas = LatticeGas(box(), seed=3, p=0.0, q=0.0, k=0.0, g=0.0, b=0.0)
    rng = np.random.default_rng(0)
    fluid = gas.kind == 0
    gas.moving[fluid] = rng.integers(0, 4096, fluid.sum())
    before = gas.moving.copy()
    bits = lambda m: (m[..., None] >> np.arange(12)) & 1  # noqa: E731
    gas.collide()
    assert not np.array_equal(before, gas.moving)        # collisions do happen
    np.testing.assert_array_equal(bits(before).sum(-1), bits(gas.moving).sum(-1))
    np.testing.assert_array_equal(bits(before) @ VELOCITY_X, bits(gas.moving) @ VELOCITY_X)
    np.testing.assert_array_equal(bits(before) @ VELOCITY_Y, bits(gas.moving) @ VELOCITY_Y)
    assert gas.rest.sum() == 0


def test_dissipation_stops_particles_but_keeps_mass():
    gas = LatticeGas(box(), seed=3, p=0.8, q=0.5)
    fluid = gas.kind == 0
    gas.moving[fluid] = np.random.default_rng(1).integers(0, 4096, fluid.sum())
    total = gas.total
    gas.collide()
    assert gas.total == total and gas.rest.sum() > 0


@pytest.mark.parametrize("wall_model", ["stop", "random"])
def test_mass_is_conserved_in_a_closed_box(wall_model):
    gas = LatticeGas(box(), seed=2, b=0.3, wall_model=wall_model)
    gas.fill(np.indices(gas.kind.shape)[0] < 15, 1.5)
    total = gas.total
    for _ in range(5):
        gas.advance(20)
        assert gas.total == total


def test_silo_discharge_conserves_mass_and_is_reproducible():
    from mesolab.silo import build_silo

    silo = build_silo(grid="hexagonal", cell=0.002, width=0.04, height=0.05, hopper_angle=60,
                      outlet=0.008)
    kind = np.where(silo.interior, 0, 1).astype(np.int8)
    kind[:2, silo.outlet % kind.shape[1]] = 2
    runs = []
    for _ in range(2):
        gas = LatticeGas(kind, seed=5)
        gas.fill(silo.fill, 1.0)
        initial = gas.total
        gas.open_outlet()
        out = gas.advance(300)
        assert out > 0 and gas.total + out == initial
        runs.append(gas.particles())
    np.testing.assert_array_equal(runs[0], runs[1])


def test_parameters_are_validated():
    with pytest.raises(InputError, match="automaton.g"):
        LatticeGas(box(), g=1.5)
    with pytest.raises(InputError, match="wall_model"):
        LatticeGas(box(), wall_model="sticky")
