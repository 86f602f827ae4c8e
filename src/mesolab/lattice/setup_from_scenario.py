"""From a validated scenario to the specimen, its phase materials and beam phases."""

from __future__ import annotations

from mesolab.lattice.scenario import Scenario
from mesolab.specimen.build import Specimen, build_specimen


def materials_and_phases(scenario: Scenario) -> tuple[Specimen, list, object]:
    """Build the specimen; one-phase scenarios use ``[material]`` for every beam."""
    specimen = build_specimen(scenario.specimen)
    return specimen, [scenario.material], None
