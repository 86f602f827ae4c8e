"""The bar-wave test: a sin^2 stress pulse runs at the bar speed and reflects with the
sign the end condition demands."""

from __future__ import annotations

import numpy as np
import pytest

from mesolab.core import Simulation
from mesolab.errors import InputError
from mesolab.fem import bar_wave, box_mesh, internal_force
from mesolab.fem.wave import arrival_tolerance, chain_group_velocity

E, RHO, S = 30e9, 2400.0, -1e6
C0 = np.sqrt(E / RHO)


def strike(poisson_ratio=0.0, far_end="free", divisions=(100, 2, 2), width=0.05, **options):
    """Run the bar-wave setup on a 1 m bar, recording every step; returns the setup,
    its results and the peak |reaction| of the far end's supports [N]."""
    mesh = box_mesh(1.0, width, width, divisions)
    setup = bar_wave(mesh, E, poisson_ratio, RHO, pulse_stress=S, far_end=far_end, **options)
    simulation = Simulation(setup.state, setup.engines, safety=0.8)
    steps = int(np.ceil(setup.duration / simulation.time_step))
    rows, reaction = [(0, *setup.record(simulation))], 0.0
    for _ in range(steps):
        simulation.advance()
        rows.append((simulation.step, *setup.record(simulation)))
        reaction = max(reaction, abs(setup.state.reaction[:, 0].sum()))
    return setup, setup.results(np.array(rows), simulation.time_step), reaction


def test_pulse_arrives_at_x_over_c0_within_the_mesh_dispersion():
    """nu = 0: the mesh is an exact lumped 1D chain, whose group velocity is below c_0 at
    every wavenumber, so the front is never early (beyond a time step of timing slack)
    and late by at most x / c_0 (c_0 / v_g - 1) at the pulse's central wavenumber
    k = 2 pi / (c_0 T). Here c_0 T = 20 elements: 0.95 % of x / c_0 plus the step."""
    setup, results, _ = strike()
    x = np.array(results["stations"])
    delay = np.array(results["arrival_delay"])
    allowed = np.array(results["arrival_tolerance"])
    slack = allowed - arrival_tolerance(x, setup.pulse_duration, setup.element_length,
                                        results["courant_number"], 0.0, setup.gyration_radius, C0)
    time_step = results["courant_number"] * setup.element_length / C0
    assert np.allclose(slack, time_step)                    # records every step: one step
    assert allowed[-1] < 0.02 * x[-1] / C0                  # the tolerance is tight
    assert np.all(delay >= -slack)                          # never ahead of c_0
    assert np.all(delay <= allowed)
    assert results["arrivals_within_tolerance"]
    # the front speed is c_0, slowed by at most the mesh's group-velocity defect
    k = 2 * np.pi / (C0 * setup.pulse_duration)
    defect = 1 - chain_group_velocity(k, setup.element_length, results["courant_number"])
    assert -defect <= results["front_speed_relative_error"] <= 1e-3
    # the incident pulse keeps its amplitude (no damping, weak dispersion)
    assert np.allclose(results["incident_peak_stress"], S, rtol=0.02)


def test_free_end_reflects_tension_and_fixed_end_compression():
    """A free end keeps zero stress, so the reflection cancels the pulse there: it comes
    back as tension of the same size. A fixed end keeps zero velocity: the reflection
    has the pulse's sign, and the wall feels twice the pulse's stress."""
    _, free, _ = strike(far_end="free")
    _, fixed, fixed_reaction = strike(far_end="fixed")
    for ratio in free["reflection_ratio"]:
        assert ratio == pytest.approx(-1.0, abs=0.05)
    for ratio in fixed["reflection_ratio"]:
        assert ratio == pytest.approx(1.0, abs=0.05)
    assert np.all(np.array(free["reflected_peak_stress"]) > 0)      # tension
    assert np.all(np.array(fixed["reflected_peak_stress"]) < 0)     # compression
    area = 0.05 * 0.05
    assert fixed_reaction / area == pytest.approx(2 * abs(S), rel=0.03)
    # the incident passes are the same: the far end cannot act before the wave gets there
    assert free["arrival_times"] == fixed["arrival_times"]


def test_lateral_faces_free_give_the_bar_speed_not_the_dilatational_speed():
    """nu = 0.25: the tetrahedra's dilatational speed is 9.5 % above c_0, but a bar with
    free lateral faces carries long waves at c_0, slowed only by Rayleigh-Love's lateral
    inertia and the mesh's dispersion (both within the summary's tolerance)."""
    setup, results, _ = strike(poisson_ratio=0.25)
    c_d = results["dilatational_wave_speed"]
    assert c_d / C0 - 1 > 0.09
    x = np.array(results["stations"])
    tolerance = np.array(results["arrival_tolerance"])
    assert np.all(np.abs(np.array(results["arrival_delay"])) <= tolerance)
    speed = results["front_speed"]
    assert abs(speed / C0 - 1) <= (tolerance / (x / C0)).max()
    assert (c_d - speed) > 5 * abs(speed - C0)
    assert results["reflection_ratio"][-1] == pytest.approx(-1.0, abs=0.1)


def test_arrival_tolerance_grows_with_element_size_and_lateral_inertia():
    x, period = np.array([0.5]), 0.2 / C0
    base = arrival_tolerance(x, period, 0.01, 0.5, 0.0, 0.02, C0)[0]
    assert 0 < base < arrival_tolerance(x, period, 0.02, 0.5, 0.0, 0.02, C0)[0]
    assert base < arrival_tolerance(x, period, 0.01, 0.5, 0.3, 0.02, C0)[0]
    # a Courant number of 1 makes the 1D chain exact: no dispersion at all
    assert arrival_tolerance(x, period, 0.01, 1.0, 0.0, 0.02, C0)[0] == pytest.approx(0, abs=1e-15)


def test_uniform_traction_shares_balance_a_uniform_stress_exactly():
    """The nodal loads of a uniform traction (a third of each face triangle per corner)
    are exactly the boundary forces of the uniform stress field S: with u of that field,
    -K u plus the end-face loads vanish at every node, on a distorted mesh too."""
    mesh = box_mesh(0.4, 0.1, 0.12, (6, 3, 2), scheme="five", distortion=0.2, seed=8)
    from mesolab.fem import elastic_state

    nu = 0.3
    state = elastic_state(mesh, E, nu, RHO)
    x = state.initial_position
    state.displacement[:] = S / E * x * np.array([1.0, -nu, -nu])
    load = np.zeros_like(x)
    load[:, 0] = S * (mesh.face_area_shares(0, 0.4, 1e-12) - mesh.face_area_shares(0, 0.0, 1e-12))
    assert mesh.face_area_shares(0, 0.0, 1e-12).sum() == pytest.approx(0.1 * 0.12, rel=1e-12)
    residual = internal_force(state) + load
    assert np.abs(residual).max() < 1e-9 * abs(S) * 0.1 * 0.12


@pytest.mark.parametrize("options, message", [
    ({"pulse_stress": 0.0}, "test.pulse_stress"),
    ({"far_end": "sticky"}, "test.far_end"),
    ({"stations": (0.5, 1.0)}, "test.stations"),
    ({"pulse_duration": 0.6 / C0}, "test.pulse_duration must be < 2 \\(L - x_last\\)"),
    ({"duration": -1.0}, "test.duration"),
])
def test_bad_wave_values_name_the_parameter(options, message):
    with pytest.raises(InputError, match=message):
        bar_wave(box_mesh(1.0, 0.05, 0.05, (10, 1, 1)), E, 0.0, RHO, **options)


def test_the_pulse_gives_the_free_bar_its_impulse_and_the_bar_keeps_it():
    """Momentum: the struck end's load integrates to |S| A T / 2 (sin^2 averages 1/2), the
    internal forces sum to zero, so after the pulse the bar's momentum is the impulse of
    the sampled load, sum F(t_n) dt (within 0.1 % of the integral), to round-off and at
    every later step."""
    mesh = box_mesh(1.0, 0.05, 0.05, (40, 1, 1))
    setup = bar_wave(mesh, E, 0.2, RHO, pulse_stress=S, pulse_duration=0.2 / C0)
    load = setup.engines[1]
    assert load.factor(0.25 * load.duration) == pytest.approx(0.5)
    assert load.factor(load.duration) == 0.0 and load.factor(-1e-9) == 0.0
    simulation = Simulation(setup.state, setup.engines, safety=0.8)
    state = setup.state
    after = int(np.ceil(load.duration / simulation.time_step))
    impulse = abs(S) * 0.05 * 0.05 * simulation.time_step * sum(
        load.factor(n * simulation.time_step) for n in range(after))
    assert impulse == pytest.approx(abs(S) * 0.05 * 0.05 * load.duration / 2, rel=1e-3)
    momenta = []
    for _ in range(3):
        simulation.run(after)
        momenta.append(float(state.mass @ state.velocity[:, 0]))
    np.testing.assert_allclose(momenta, impulse, rtol=1e-9)
    assert np.abs(state.mass @ state.velocity[:, 1:]).max() < 1e-12 * impulse
