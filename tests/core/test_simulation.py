"""The engine framework (App. B.3): the loop, triggers, time step and checkpoints.

A one-degree-of-freedom oscillator, written as a state and two engines, is the smallest
model with known physics: its period, its bounded energy under a symplectic integrator,
and its continuation from a checkpoint to the same numbers bit for bit.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from mesolab.core import Engine, Every, Recorder, Simulation, State
from mesolab.errors import InputError


@dataclasses.dataclass
class Oscillator(State):
    position: np.ndarray
    velocity: np.ndarray
    force: np.ndarray
    mass: float = 2.0


class Spring(Engine):
    def __init__(self, stiffness: float):
        self.stiffness = stiffness

    def apply(self, state, simulation):
        state.force[:] = -self.stiffness * state.position

    def critical_time_step(self, state):
        return 2.0 / math.sqrt(self.stiffness / state.mass)   # central difference: dt < 2/omega


class SymplecticEuler(Engine):
    """Leapfrog in kick-drift form; counts its calls to have engine data to checkpoint."""

    def __init__(self):
        self.calls = 0

    def apply(self, state, simulation):
        state.velocity += simulation.time_step * state.force / state.mass
        state.position += simulation.time_step * state.velocity
        self.calls += 1

    def arrays(self):
        return {"calls": np.asarray(self.calls)}

    def restore(self, arrays):
        self.calls = int(arrays["calls"])


STIFFNESS = 50.0
OMEGA = math.sqrt(STIFFNESS / 2.0)


def oscillator(**options) -> Simulation:
    state = Oscillator(position=np.array([1.0]), velocity=np.array([0.0]), force=np.zeros(1))
    return Simulation(state, [Spring(STIFFNESS), SymplecticEuler()], **options)


def energy(state: Oscillator) -> float:
    return 0.5 * state.mass * state.velocity[0] ** 2 + 0.5 * STIFFNESS * state.position[0] ** 2


def test_auto_time_step_is_the_safety_fraction_of_the_critical_one():
    simulation = oscillator(time_step="auto", safety=0.1)
    assert simulation.time_step == pytest.approx(0.1 * 2.0 / OMEGA)


class AddedSpring(Spring):
    """A second spring on the same mass: adds its force to the first one's."""

    def apply(self, state, simulation):
        state.force[:] -= self.stiffness * state.position


@pytest.mark.parametrize("factor, bounded", [(0.98, True), (1.02, False)])
def test_springs_of_several_engines_add_up_in_the_critical_time_step(factor, bounded):
    # omega^2 = (k_1 + k_2) / m: 1 / sqrt(dt_1^-2 + dt_2^-2) is the exact limit, below
    # either engine's own (min(dt_1, dt_2) would be 1.15 times too large here)
    state = Oscillator(position=np.array([1.0]), velocity=np.array([0.0]), force=np.zeros(1))
    engines = [Spring(STIFFNESS), AddedSpring(0.75 * STIFFNESS), SymplecticEuler()]
    critical = Simulation(state, engines, time_step=1e-3).critical_time_step()
    assert critical == pytest.approx(2.0 / math.sqrt(1.75 * STIFFNESS / state.mass), rel=1e-12)
    simulation = Simulation(state, engines, time_step=factor * critical)
    # below the limit the amplitude stays under 1 / sqrt(1 - (omega dt / 2)^2) = 5
    simulation.run(20_000, stop=lambda sim: abs(sim.state.position[0]) > 100.0, check_every=10)
    assert (abs(state.position[0]) < 10.0) == bounded


def test_period_and_bounded_energy_of_the_oscillator():
    simulation = oscillator(time_step=0.002)
    crossings = []

    def record(sim):
        if sim.state.position[0] >= 0.0 > previous[0]:
            crossings.append(sim.time)
        previous[0] = sim.state.position[0]

    previous = [1.0]
    simulation.recorders.append(Recorder(Every(1), record))
    start = energy(simulation.state)
    energies = []
    simulation.recorders.append(Recorder(Every(7), lambda sim: energies.append(energy(sim.state))))
    simulation.run(int(10 * 2 * math.pi / OMEGA / 0.002))
    periods = np.diff(crossings)
    assert periods.mean() == pytest.approx(2 * math.pi / OMEGA, rel=1e-4)
    # symplectic Euler: with x and v half a step apart the energy oscillates by
    # O(omega dt) about a constant and does not drift over ten periods
    energies = np.array(energies)
    assert np.abs(energies - start).max() / start < OMEGA * 0.002
    period = len(energies) // 10
    assert energies[-period:].mean() == pytest.approx(energies[:period].mean(), rel=1e-4)


def test_recorders_run_after_the_steps_their_trigger_names():
    simulation = oscillator(time_step=0.001)
    seen = []
    simulation.recorders.append(Recorder(Every(3), lambda sim: seen.append(sim.step)))
    simulation.run(10)
    assert seen == [3, 6, 9]
    assert simulation.time == pytest.approx(10 * 0.001)


def test_run_stops_when_asked_and_calls_between_at_each_check():
    simulation = oscillator(time_step=0.001)
    checks = []
    taken = simulation.run(1000, stop=lambda sim: sim.state.position[0] < 0.5,
                           between=lambda sim: checks.append(sim.step), check_every=10)
    assert taken < 1000 and taken % 10 == 0
    assert simulation.state.position[0] < 0.5
    assert checks == list(range(10, taken + 1, 10))


def test_checkpoint_continues_to_the_same_numbers_bit_for_bit():
    straight = oscillator(time_step=0.003)
    straight.run(900)
    first = oscillator(time_step=0.003)
    first.run(400)
    saved = {name: np.array(value) for name, value in first.arrays().items()}
    first.run(100)                               # the saved arrays are copies, not views
    resumed = oscillator(time_step=0.003)
    resumed.restore(saved)
    resumed.run(500)
    assert resumed.step == straight.step == 900
    assert resumed.state.position[0] == straight.state.position[0]
    assert resumed.state.velocity[0] == straight.state.velocity[0]
    assert resumed.engines[1].calls == 900
    assert resumed.time == straight.time


def test_a_checkpoint_of_another_time_step_is_refused():
    first = oscillator(time_step=0.003)
    first.run(5)
    with pytest.raises(InputError, match="time step"):
        oscillator(time_step=0.002).restore(first.arrays())
    with pytest.raises(InputError, match="clock"):
        oscillator(time_step=0.003).restore({"state.position": np.zeros(1)})


@pytest.mark.parametrize("options, match", [
    ({"time_step": -1.0}, "time_step must be > 0"),
    ({"time_step": "soon"}, "time_step must be > 0"),
    ({"time_step": 0.1, "safety": 1.5}, "safety must be in"),
])
def test_bad_simulation_input_names_the_parameter(options, match):
    with pytest.raises(InputError, match=match):
        oscillator(**options)


def test_auto_time_step_needs_a_limiting_engine_and_engines_are_required():
    state = Oscillator(position=np.zeros(1), velocity=np.zeros(1), force=np.zeros(1))
    with pytest.raises(InputError, match="needs an engine that limits"):
        Simulation(state, [SymplecticEuler()])
    with pytest.raises(InputError, match="at least one engine"):
        Simulation(state, [], time_step=0.1)
    with pytest.raises(InputError, match="Engine instances"):
        Simulation(state, [lambda s, sim: None], time_step=0.1)


def test_every_rejects_a_non_positive_period():
    with pytest.raises(InputError, match="Every.steps"):
        Every(0)


def test_state_restore_checks_fields_and_kinds():
    state = Oscillator(position=np.zeros(3), velocity=np.zeros(3), force=np.zeros(3))
    arrays = state.arrays()
    arrays["position"] = np.arange(5.0)          # a grown array is fine (contact lists grow)
    state.restore(arrays)
    assert state.position.shape == (5,) and state.mass == 2.0
    with pytest.raises(InputError, match="lacks the state field 'velocity'"):
        state.restore({"position": np.zeros(3), "force": np.zeros(3), "mass": 1.0})
    arrays["force"] = np.zeros(3, dtype=np.int32)
    with pytest.raises(InputError, match="'force' has dtype"):
        state.restore(arrays)
