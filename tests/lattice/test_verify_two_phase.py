"""The Sect. 5.2 case of ``mesolab verify``: two-phase scenarios on the matrix's lattice."""

from __future__ import annotations

import numpy as np

from mesolab.lattice.scenario import parse_scenario
from mesolab.lattice.setup_from_scenario import materials_and_phases
from mesolab.lattice.verify_two_phase import MATRIX, two_phase
from mesolab.specimen.phases import AGGREGATE, BOND
from mesolab.specimen.phases import MATRIX as MATRIX_PHASE


def test_two_phase_has_no_bond_and_shares_the_matrix_lattice():
    alone = parse_scenario(two_phase(0.03, 0.002, None, 2))
    mixed = parse_scenario(two_phase(0.03, 0.002, 0.5, 2))
    assert alone.material.eps_min == MATRIX["eps_min"] and alone.material.k_l == MATRIX["k_l"]
    specimen_alone, _, phase_alone = materials_and_phases(alone)
    specimen_mixed, materials, phase_mixed = materials_and_phases(mixed)
    # the aggregates only assign phases: the same nodes and beams
    assert np.array_equal(specimen_alone.position, specimen_mixed.position)
    assert np.array_equal(specimen_alone.beams, specimen_mixed.beams)
    assert phase_alone is None  # one phase: the matrix
    assert np.any(phase_mixed == AGGREGATE)
    # beams across an aggregate's boundary keep the bond id but get the matrix's material
    assert materials[BOND] == materials[MATRIX_PHASE]
    # Table 5.4: the matrix of the two-phase material is the one-phase material
    assert materials[MATRIX_PHASE].eps_min == MATRIX["eps_min"]
    assert materials[AGGREGATE].young == 60e9
