"""Quasi-static uniaxial extension (Fig. B.5): the beam returns the input E and nu."""

from __future__ import annotations

import numpy as np
import pytest

from mesolab.core import Simulation
from mesolab.errors import InputError
from mesolab.fem import box_mesh, strain_stress
from mesolab.fem.setups import first_axial_period, fit_elastic, uniaxial_extension

E, NU, RHO = 30e9, 0.2, 2400.0


def pull(mesh, strain=1e-3, **options):
    setup = uniaxial_extension(mesh, E, NU, RHO, strain=strain, **options)
    simulation = Simulation(setup.state, setup.engines, safety=0.8)
    steps = int(np.ceil(setup.loading_time / simulation.time_step))
    rows = [(0, 0.0, 0.0, 0.0)]
    every = max(1, steps // 100)
    while simulation.step < steps:
        simulation.run(min(every, steps - simulation.step))
        rows.append((simulation.step, *setup.measure()))
    return setup, np.array(rows)


@pytest.mark.parametrize("scheme, distortion, strain", [
    ("six", 0.0, 1e-3), ("five", 0.2, 1e-3), ("six", 0.15, -2e-3)])
def test_measured_elastic_constants_equal_the_input(scheme, distortion, strain):
    mesh = box_mesh(0.4, 0.1, 0.12, (8, 2, 3), scheme=scheme, distortion=distortion, seed=3)
    setup, curve = pull(mesh, strain)
    young, poisson = fit_elastic(curve, 0.25 * strain)
    assert young == pytest.approx(E, rel=1e-2)
    assert poisson == pytest.approx(NU, rel=1e-2)
    assert curve[-1, 1] == pytest.approx(strain, rel=1e-3)          # the target is reached
    # the stress field is the uniform uniaxial one: no lateral restraint anywhere
    _, stress = strain_stress(setup.state)
    axial = stress[:, 0, 0]
    assert np.abs(axial / axial.mean() - 1).max() < 1e-2
    others = stress.reshape(-1, 9)[:, [1, 2, 4, 5, 8]]
    assert np.abs(others).max() < 1e-2 * abs(axial.mean())
    # quasi-static: the held face's reaction balances the pulled face's
    assert abs(setup.state.reaction[:, 0].sum()) < 1e-2 * abs(setup.state.reaction[setup.pulled, 0].sum())


def test_without_damping_a_sudden_pull_is_not_quasi_static():
    """The check above can fail: a pull over one period of the first axial mode, at full
    speed from the first step and undamped, leaves a stress wave ringing in the beam."""
    mesh = box_mesh(0.4, 0.1, 0.1, (8, 2, 2))
    period = first_axial_period(0.4, E, RHO)
    setup, _ = pull(mesh, strain_rate=1e-3 / period, ramp_fraction=0.0, local_damping=0.0)
    _, stress = strain_stress(setup.state)
    axial = stress[:, 0, 0]
    assert np.abs(axial / axial.mean() - 1).max() > 5e-2


@pytest.mark.parametrize("options, message", [
    ({"strain": 0.0}, "test.strain"),
    ({"strain": 0.2}, "test.strain"),
    ({"strain_rate": -1.0}, "test.strain_rate"),
    ({"ramp_fraction": 1.0}, "test.ramp_fraction"),
    ({"local_damping": 1.0}, "local_damping"),
])
def test_bad_setup_values_name_the_parameter(options, message):
    with pytest.raises(InputError, match=message):
        uniaxial_extension(box_mesh(0.4, 0.1, 0.1, (2, 1, 1)), E, NU, RHO, **options)
