"""Shared helpers of the lattice validation runs."""

from pathlib import Path

import numpy as np

from mesolab.analysis.cracks import main_axis_angle
from mesolab.lattice.runner import LatticeRun
from mesolab.lattice.scenario import parse_scenario


def run_case(tmp: Path, specimen: dict, material: dict, loading: dict, every: int = 100):
    """Run a scenario to its stop rule; returns (summary, run)."""
    scenario = parse_scenario({
        "specimen": specimen, "material": material, "loading": loading,
        "output": {"every": every, "vtk_every": 0, "checkpoint_seconds": 600}})
    run = LatticeRun(scenario, tmp, quiet=True)
    return run.run(), run


def broken_beams(run):
    """Centres and unit directions of the removed beams."""
    s = run.state
    broken = ~s.alive
    centre = 0.5 * (s.position[s.node_a[broken]] + s.position[s.node_b[broken]])
    return centre, s.direction[broken], s.broken_step[broken]


def principal_angle(points: np.ndarray) -> float:
    """Angle (degrees, 0-180) of the main axis of a 2D point cloud from the x axis."""
    return main_axis_angle(points)
