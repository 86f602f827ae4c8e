"""Janssen's silo effect: frictional walls carry part of a granular column's weight.

A column of spheres settles under gravity in a 10 x 10 mm box with an open top (Cundall
damping while settling, then none). Janssen (1895): the base carries the fraction
``(lambda / H) (1 - exp(-H / lambda))`` of the weight of a column of height H, with
one length ``lambda = D / (4 mu_w K)``, when the friction along the walls is developed;
with frictionless walls the base carries all of it.

How much friction a column at rest has developed depends on how it came to rest: the
settled base shares of one packing at three time steps (safety 0.7, 0.9, 1.0) were
0.80-0.94 at H = 20 mm and 0.37-0.55 at H = 56 mm, and their Janssen lengths did not
agree (23-150 mm; one settling history had given 44 and 41 mm). So the walls' friction
is developed the way a silo develops it, by letting the column slide: the base is
lowered at 2 mm/s by 0.4 mm and the forces are averaged over the second half of that.
Measured (K_n 1e4 N/m, 30 degrees, seeds 1-3 at three time steps): base and walls
together 0.995-1.014 of the weight; the base 0.50-0.64 of it at H = 20 mm and 0.18-0.31
at 56 mm; the spheres roll as well as slide along the walls, so the walls' shear is
only about a third of ``tan(phi) x`` their normal force (0.28-0.38 for the short
columns at safety 0.9); Janssen's lambda 12.7-20.4 mm from the
short columns and 10.1-18.4 mm from the tall ones (the seeds' means agree within 0.72-
1.01: the short column, two widths tall, is where the base and the free top matter).
The default tests' bounds over packings 1-8 (AMD EPYC, AVX2, 2026-12-22; packings differ
across machines): sliding base 0.48-0.65 of the weight (bound 0.7), base and walls
0.999-1.002, mobilised wall friction 0.16-0.23, frictionless base 1.000-1.0024 of the
weight averaged over 20 000 steps (bound 0.01 either side; over 5 000 steps it had been
0.985-1.005 against a bound of 0.02, the column's ringing), and 0.9999-1.0000 with the
column's inertia counted (bound 0.002).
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


def column(count: int, friction_angle: float, side: float = 0.01, seed: int = 1,
           lowered: float = 4e-4, speed: float = 0.002, resting: int = 5_000) -> dict:
    """Settle ``count`` spheres in the box, then lower the base by ``lowered`` [m] at
    ``speed`` [m/s] (0: leave it) and average the wall forces over the second half of
    the lowering (over ``resting`` steps when it stays). Returns the base's and the base
    plus the side walls' vertical force over the weight, the side walls' vertical over
    their normal force, the column's vertical momentum gained over the averaging
    window per unit of its duration, over the weight (``inertia``: what the walls' mean
    force differs from the weight by, by Newton's second law), and the fill height H
    [m]."""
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
                            safety=0.9)
    simulation.run(40_000)
    # Cundall's damping opposes the motion with a share of the force, gravity included, so
    # it could hold weight as a friction would: the equilibrium is judged without it
    simulation.engines[-1].local_damping = 0.0
    simulation.run(5_000)
    samples = resting // 10
    if lowered > 0:
        steps = int(round(lowered / (speed * simulation.time_step)))
        state.wall_velocity[BOTTOM] = -speed
        simulation.run(steps - steps // 2)
        samples = steps // 20
    base = shear = normal = 0.0
    momentum = float(state.mass @ state.velocity[:, 2])
    for _ in range(samples):
        simulation.run(10)
        on_base = state.wall_contact[:, 1] == BOTTOM
        side_force = state.wall_contact_force[~on_base]
        axis = state.wall_contact[~on_base, 1] // 2          # x walls 0-1, y walls 2-3
        base += state.wall_contact_force[on_base, 2].sum() / samples
        shear += side_force[:, 2].sum() / samples
        normal += np.abs(side_force[np.arange(len(axis)), axis]).sum() / samples
    weight = float(state.mass.sum()) * 9.81
    gained = float(state.mass @ state.velocity[:, 2]) - momentum
    return {"base": base / weight, "total": (base + shear) / weight,
            "mobilised": shear / normal if normal > 0 else 0.0,
            "inertia": gained / (samples * 10 * simulation.time_step) / weight,
            "height": float(state.top() - state.wall_position[BOTTOM])}


def janssen_length(height: float, share: float) -> float:
    """lambda [m] for which (lambda / H)(1 - exp(-H / lambda)) = share."""
    ratio = brentq(lambda x: (1.0 - math.exp(-x)) / x - share, 1e-9, 100.0)
    return height / ratio


def test_frictionless_walls_leave_the_whole_weight_on_the_base():
    settled = column(150, 0.0, lowered=0.0, resting=20_000)
    assert settled["total"] == settled["base"]                  # no wall friction at all
    # Undamped, the column at rest still rings, so over a window the base's mean force
    # differs from the weight by the momentum the column gained in it: over 5 000 steps
    # by up to 0.015 of the weight (packing 6), over 20 000 by at most 0.0024 (packings
    # 1-8). With that inertia counted the base carries the weight to 1e-4; what is left
    # is the sampling of the force every tenth step.
    assert settled["base"] - settled["inertia"] == pytest.approx(1.0, abs=2e-3)
    assert settled["base"] == pytest.approx(1.0, abs=0.01)


def test_frictional_walls_carry_part_of_the_weight_of_a_sliding_column():
    sliding = column(150, 30.0)
    assert sliding["base"] < 0.7                          # the walls' friction holds the rest
    assert sliding["total"] == pytest.approx(1.0, abs=0.02)   # and together they hold it
    # Coulomb: no wall contact's shear exceeds tan(phi) times its normal force
    assert 0.0 < sliding["mobilised"] <= math.tan(math.radians(30.0))


@pytest.mark.validation
def test_a_taller_column_rests_less_on_its_base_with_about_one_janssen_length():
    lengths = {150: [], 450: []}
    for seed in (1, 2, 3):
        short, tall = column(150, 30.0, seed=seed), column(450, 30.0, seed=seed)
        assert tall["base"] < short["base"] - 0.15
        assert tall["total"] == pytest.approx(1.0, abs=0.02)
        for count, run in ((150, short), (450, tall)):
            lengths[count].append(janssen_length(run["height"], run["base"]))
    # one length for both heights, within the spread the time steps gave (0.72-1.01)
    assert np.mean(lengths[450]) == pytest.approx(np.mean(lengths[150]), rel=0.35)
    # lambda = D / (4 mu_w K) with D = 10 mm: K mu_w = D / (4 lambda) from 0.1 to 0.3
    for length in lengths[150] + lengths[450]:
        assert 0.1 < 0.01 / (4.0 * length) < 0.3
