"""The compiled kernels against the plain reference transcription (tests/lattice/lattice_reference.py)."""

import numpy as np
import pytest
from lattice_helpers import make_lattice
from lattice_reference import ReferenceLattice

from mesolab.lattice.material import Material


def _reference_for(lattice):
    s, b = lattice.state, lattice.boundary
    ref = ReferenceLattice(s.position.copy(), np.column_stack((s.node_a, s.node_b)),
                           lattice.table, (b.node_group, b.mode, b.vector, b.axis,
                                           b.centre, b.angle),
                           fracture=lattice.fracture)
    ref.phase = [int(p) for p in s.phase]
    return ref


@pytest.mark.parametrize("dimension, test, edges", [
    (2, "tension", "smooth"), (2, "compression", "rough"), (2, "shear", "rough"),
    (3, "tension", "smooth"), (3, "shear", "rough"), (3, "torsion", "rough"),
])
def test_fast_kernels_match_reference(dimension, test, edges):
    # large increments so that beams break within the few steps the reference can afford
    increment = {"torsion": 0.02, "compression": 5e-3}.get(test, 1.5e-3)
    lattice, _ = make_lattice(dimension=dimension, test=test, edges=edges,
                              increment=increment,
                              size=None if dimension == 2 else [3.0, 3.0, 3.0])
    ref = _reference_for(lattice)
    for _ in range(4):
        lattice.advance(5)
        ref.advance(5)
        scale = np.abs(ref.positions()).max()
        np.testing.assert_allclose(lattice.state.position, ref.positions(), rtol=0,
                                   atol=1e-11 * scale)
        np.testing.assert_array_equal(lattice.state.alive, np.array(ref.alive))
    np.testing.assert_array_equal(lattice.state.broken_step, np.array(ref.broken_step))
    assert (~lattice.state.alive).sum() > 0, "the comparison should cover beam removal"


def test_reference_matches_with_torsion_off_and_phases():
    material = Material(eps_min=2e-3, p=0.3, k_t=0.0)
    stiff = Material(eps_min=1e-3, k_l=3.0, p=0.7, p_compression=0.1, k_t=0.0)
    lattice, _ = make_lattice(dimension=3, increment=1e-3, material=material)
    lattice.state.phase[::3] = 1
    lattice.materials.append(stiff)
    from mesolab.lattice.material import material_table

    lattice.table = material_table(lattice.materials)
    ref = _reference_for(lattice)
    lattice.advance(15)
    ref.advance(15)
    np.testing.assert_allclose(lattice.state.position, ref.positions(), rtol=0, atol=1e-11 * 4)
