"""From a validated scenario to the specimen, its phase materials and beam phases."""

from __future__ import annotations

import numpy as np

from mesolab.lattice.scenario import Scenario
from mesolab.specimen.aggregates import generate_aggregates
from mesolab.specimen.build import Specimen, build_specimen
from mesolab.specimen.phases import assign_phases


def materials_and_phases(scenario: Scenario) -> tuple[Specimen, list, np.ndarray | None]:
    """Build the specimen, and for ``[phases]`` its aggregates and beam phases.

    Returns
    -------
    specimen : Specimen
        With ``aggregates`` set for multi-phase specimens.
    materials : list of Material
        By phase id.
    phase : ndarray of int8 or None
        Phase of every beam (None: one phase).
    """
    specimen = build_specimen(scenario.specimen)
    if scenario.phases is None:
        return specimen, [scenario.material], None
    aggregates = generate_aggregates(scenario.specimen.size,
                                     **scenario.aggregates.model_dump())
    phase = assign_phases(specimen.position, specimen.beams[:, 0], specimen.beams[:, 1],
                          aggregates.centres, aggregates.diameters)
    specimen.phase = phase
    specimen.aggregates = aggregates
    return specimen, scenario.phases.materials(), phase
