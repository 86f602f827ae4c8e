"""Janssen's silo effect: frictional walls carry part of a granular column's weight.

A column of spheres settles under gravity in a 10 x 10 mm box with an open top (Cundall
damping while settling, then none, the wall forces averaged over the last 5 000 steps).
Janssen (1895): the base carries the fraction ``(lambda / H) (1 - exp(-H / lambda))`` of
the weight of a column of height H, ``lambda = D / (4 mu_w K)``; with frictionless walls
it carries all of it. Measured (seed 1, K_n 1e4 N/m, 30 degrees): frictionless walls
0.989 (150 spheres) and 0.9986 (450); 30 degrees: 0.803 at H = 20 mm and 0.543 at 56 mm
(H: the top of the highest sphere), the base and the walls' friction together 1.000 and
0.991 of the weight; Janssen's lambda from each height 44.1 and 40.5 mm (so K = D / (4
mu_w lambda) = 0.10: the walls' friction is not fully mobilised).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from mesolab.core import Simulation
from mesolab.dem import (
    ContactLaw,
    SphereState,
    draw_radii,
    random_packing,
    rebuild_contacts,
    standard_engines,
)

BOTTOM = 4


def settled_column(count: int, friction_angle: float, side: float = 0.01, seed: int = 1):
    """(base force, base + wall friction force) over the weight, and the fill height."""
    rng = np.random.default_rng(seed)
    radius = draw_radii(count, 0.001, 0.00125, rng)
    height = count * (4 / 3 * math.pi * 0.00113**3) / (0.3 * side * side)  # loose fill
    upper = np.array([side, side, height])
    state = SphereState.from_spheres(random_packing(np.zeros(3), upper, radius, seed=seed),
                                     radius, 2600.0, box=(np.zeros(3), upper))
    state.wall_active[5] = False                                         # open top
    law = ContactLaw(1.0e4, 5.0e3, friction_angle=friction_angle, damping_ratio=0.3)
    rebuild_contacts(state, 1e-5)
    simulation = Simulation(state, standard_engines(law, 1e-5, local_damping=0.3),
                            safety=0.3)
    simulation.run(40_000)
    # Cundall's damping opposes the motion with a share of the force, gravity included, so
    # it could hold weight as a friction would: the equilibrium is judged without it
    simulation.engines[-1].local_damping = 0.0
    simulation.run(10_000)
    base = walls = 0.0
    samples = 500
    for _ in range(samples):
        simulation.run(10)
        on_base = state.wall_contact[:, 1] == BOTTOM
        base += state.wall_contact_force[on_base, 2].sum() / samples
        walls += state.wall_contact_force[~on_base, 2].sum() / samples
    weight = float(state.mass.sum()) * 9.81
    return base / weight, (base + walls) / weight, float(state.top())


def janssen_length(height: float, share: float) -> float:
    """lambda [m] for which (lambda / H)(1 - exp(-H / lambda)) = share."""
    ratio = brentq(lambda x: (1.0 - math.exp(-x)) / x - share, 1e-9, 100.0)
    return height / ratio


def test_frictionless_walls_leave_the_whole_weight_on_the_base():
    share, total, _ = settled_column(150, 0.0)
    assert share == pytest.approx(1.0, abs=0.02) and total == share


def test_frictional_walls_carry_part_of_the_weight():
    share, total, _ = settled_column(150, 30.0)
    assert share < 0.9                            # the walls' friction holds the rest
    assert total == pytest.approx(1.0, abs=0.02)  # and together they hold the weight


@pytest.mark.validation
def test_a_taller_column_rests_less_on_its_base_with_one_janssen_length():
    short, _, short_height = settled_column(150, 30.0)
    tall, total, tall_height = settled_column(450, 30.0)
    assert tall < short - 0.15 and total == pytest.approx(1.0, abs=0.02)
    lengths = janssen_length(short_height, short), janssen_length(tall_height, tall)
    assert lengths[1] == pytest.approx(lengths[0], rel=0.15)
