"""Physics of the coupled step: momentum and energy through an impact, the rigid limit
of a linear contact, a granular load carried by an elastic column."""

from __future__ import annotations

import math

import numpy as np
import pytest
from coupling_reference import block, impact
from dem_reference import pushing_only_restitution

from mesolab.coupling.runner import prepare, run_prepared
from mesolab.coupling.scenario import load


def run_impact(simulation, probe, steps):
    rows = []
    for _ in range(steps):
        simulation.advance()
        rows.append(probe.last)
    return rows


def test_free_block_impact_conserves_momentum_and_energy():
    # no gravity, no supports, no damping: a steel ball on a soft free block
    simulation, contact, probe = impact(block())
    rows = run_impact(simulation, probe, 1600)
    momentum = np.array([row["momentum"] for row in rows])
    initial = momentum[0]
    assert np.abs(momentum - initial).max() <= 1e-10 * np.linalg.norm(initial)
    energy = np.array([row["total_energy"] for row in rows])
    assert np.abs(energy - energy[0]).max() <= 0.01 * energy[0]
    assert probe.counters[0] > 100 and rows[-1]["contact_energy"] == 0.0   # hit and left
    # a free block: the ball and the block leave as two bodies of an elastic collision,
    # v' = (m - M) / (m + M) v (rigid bodies), up to what the block keeps as vibration
    # (kinetic energy about its centre of mass plus strain energy)
    state = simulation.state
    m, block_mass = float(state.spheres.mass[0]), float(state.solid.mass.sum())
    rigid = (m - block_mass) / (m + block_mass)
    last = rows[-1]
    ball_velocity = last["sphere_velocity"][2] / -1.0
    assert ball_velocity == pytest.approx(rigid, rel=0.01)    # measured 0.8759 / 0.8773
    block_velocity = (last["momentum"] - m * last["sphere_velocity"]) / block_mass
    vibration = (last["solid_kinetic"] - 0.5 * block_mass * block_velocity @ block_velocity
                 + last["strain_energy"])
    # measured: 0.28 % of the ball's energy rings in the block; the rest is translation
    assert 0.0 < vibration < 0.02 * energy[0]
    assert last["sphere_kinetic"] + last["solid_kinetic"] + last["strain_energy"] == \
        pytest.approx(energy[0], rel=0.01)
    assert last["sphere_velocity"][2] > 0                               # it bounced


@pytest.mark.parametrize("damping_ratio", [0.0, 0.2])
def test_stiff_heavy_fixed_block_gives_the_rigid_contact(damping_ratio):
    # E and rho 1e3 times the soft block's: the same wave speed (time step), a contact
    # spring 1e3 times softer than the block under the ball
    solid = block(young_modulus=1e10, density=1e6)
    simulation, contact, probe = impact(solid, damping_ratio=damping_ratio, fixed_base=True,
                                        safety=0.3)
    mass = simulation.state.spheres.mass[0]
    # half the damped period (the linear dashpot lets go when the overlap, not the
    # force, returns to zero): pi sqrt(m / K_n) / sqrt(1 - zeta^2)
    duration = math.pi * math.sqrt(mass / 1e3 / (1 - damping_ratio**2))
    steps = int((0.0005 + 1.5 * duration) / simulation.time_step)
    run_impact(simulation, probe, steps)
    measured = probe.counters[0] * simulation.time_step
    assert measured == pytest.approx(duration, rel=0.01)     # measured -0.11 %, -0.08 %
    restitution = simulation.state.spheres.velocity[0, 2] / 1.0
    expected = math.exp(-damping_ratio * math.pi / math.sqrt(1 - damping_ratio**2))
    assert restitution == pytest.approx(expected, rel=0.01)  # measured -4e-6, -1.6e-4


def test_a_contact_that_cannot_pull_gives_the_pushing_only_restitution():
    # the DEM law's option through the coupling: the restitution of x'' = -max(K x +
    # c x', 0) (Schwager and Pöschel 2007), here 0.6 of the pulling dashpot's loss
    solid = block(young_modulus=1e10, density=1e6)
    simulation, contact, probe = impact(solid, damping_ratio=0.2, fixed_base=True,
                                        safety=0.3, dashpot_pulls=False)
    mass = simulation.state.spheres.mass[0]
    steps = int((0.0005 + 1.5 * math.pi * math.sqrt(mass / 1e3)) / simulation.time_step)
    rows = run_impact(simulation, probe, steps)
    restitution = simulation.state.spheres.velocity[0, 2] / 1.0
    assert restitution == pytest.approx(pushing_only_restitution(0.2), rel=0.01)
    assert restitution > math.exp(-0.2 * math.pi / math.sqrt(1 - 0.2**2)) + 0.02
    assert min(row["contact_energy"] for row in rows) >= 0.0


GRANULAR = {
    "solid": {"length": 0.006, "width": 0.006, "height": 0.012, "divisions": [2, 2, 3],
              "young_modulus": 2e5, "poisson_ratio": 0.2, "density": 1000.0,
              "support": "base"},
    "packing": {"count": 6, "radius_min": 0.0008, "radius_max": 0.001, "density": 2600.0,
                "fill_height": 0.003, "seed": 2},
    "contact": {"normal_stiffness": 1e3, "friction_angle": 0.0, "damping_ratio": 0.3},
    "test": {"type": "granular_load", "settle_time": 0.08},
    "run": {"snapshots": 0, "sphere_damping": 0.4},
}


def test_frictionless_spheres_rest_their_weight_on_the_column(tmp_path):
    # one layer of frictionless spheres: the side walls carry no weight, the column all
    # of it (measured 0.999998), and its middle third is strained by F / (E A)
    # (Saint-Venant, away from the held base and the point loads; measured 0.986)
    scenario = load(GRANULAR)
    prepared = prepare(scenario)
    summary = run_prepared(prepared, scenario, tmp_path)
    assert summary["wall_force"] == 0.0
    assert summary["force_ratio"] == pytest.approx(1.0, abs=0.01)
    assert summary["strain_ratio"] == pytest.approx(1.0, abs=0.03)


@pytest.mark.validation
def test_example_packing_rests_on_the_column(tmp_path):
    # examples/coupling/granular_load.toml: 120 frictional spheres; the column and the
    # walls' friction carry the weight together (measured 0.997; 1.0000 at dt 9.39e-6
    # s), the mid-third strain is F / (E A) of the column's share (measured 1.011;
    # 0.996). The walls' share is locked-in friction whose sign depends on the settling
    # history (measured -1.2 % of the weight at dt 1.07e-5 s, +0.9 % at 5.3e-6 s, +1.3 %
    # at 9.39e-6 s): only its size is bounded. The overlaps stay within the time-step
    # bound's 5 % (measured 2.7 %), so no warning
    from pathlib import Path

    from mesolab.config import read_toml

    path = Path(__file__).parents[2] / "examples" / "coupling" / "granular_load.toml"
    scenario = load(read_toml(path))
    scenario.run.snapshots = 0
    summary = run_prepared(prepare(scenario), scenario, tmp_path)
    assert abs(summary["wall_force"]) < 0.05 * summary["weight"]
    assert summary["balance_ratio"] == pytest.approx(1.0, abs=0.01)
    assert summary["strain_ratio"] == pytest.approx(1.0, abs=0.03)
    assert summary["largest_overlap"] < 0.05 and "warnings" not in summary
