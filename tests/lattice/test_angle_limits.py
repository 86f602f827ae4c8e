"""Shearing and bending fracture limits tau_max, chi_max (Eq. 4.22-4.23, Table 4.6).

Independent check: a run without the limit records every beam's end angles alpha_A,
alpha_B (from the bending corrections the kernels store, rescaled to the mean over the
end's own springs; 3D rotation vectors by SciPy). The same run with the limit set must
remove exactly the beams past it, at the first step they pass it, and nothing before.
"""

import numpy as np
import pytest
from lattice_helpers import make_lattice
from scipy.spatial.transform import Rotation

from mesolab.lattice.material import Material


def _end_angles(lattice):
    """alpha_A, alpha_B per beam: (B,) in 2D, (B, 3) rotation vectors in 3D."""
    s = lattice.state
    degree = s.live_degree.astype(float)
    count = degree[s.node_a] + degree[s.node_b] - 2
    own_a = degree[s.node_a] - 1
    own_b = degree[s.node_b] - 1
    scale_a = np.divide(count, own_a, out=np.zeros_like(count), where=own_a > 0)
    scale_b = np.divide(count, own_b, out=np.zeros_like(count), where=own_b > 0)
    if s.dimension == 2:
        return s.bend_end[:, 0] * scale_a, s.bend_end[:, 1] * scale_b
    bend = s.extra["bend"]
    vectors = [Rotation.from_quat(bend[:, end, [1, 2, 3, 0]]).as_rotvec() for end in (0, 1)]
    return vectors[0] * scale_a[:, None], vectors[1] * scale_b[:, None]


def _measures(lattice):
    alpha_a, alpha_b = _end_angles(lattice)
    shear, flex = 0.5 * (alpha_a + alpha_b), 0.5 * (alpha_a - alpha_b)
    if shear.ndim == 2:
        return np.linalg.norm(shear, axis=1), np.linalg.norm(flex, axis=1)
    return np.abs(shear), np.abs(flex)


def _shear_lattice(dimension, **limits):
    # eps_min far away: only the angle limit can remove beams
    material = Material(eps_min=1.0, p=0.6, k_t=0.6, **limits)
    size = [6.0, 6.0] if dimension == 2 else [3.0, 3.0, 3.0]
    lattice, _ = make_lattice(dimension=dimension, size=size, test="shear", edges="rough",
                              increment=2e-3, material=material)
    return lattice


def _threshold_in_a_gap(history, start, relative_gap=1e-6):
    """A limit just above ``start`` that no recorded angle comes within a relative
    ``relative_gap / 2`` of: the midpoint of the first gap of at least ``relative_gap``
    between consecutive recorded values from ``start`` up.

    The kernels compute the angles with the floating-point freedoms of their hot passes
    (fused multiply-add where the CPU has it), SciPy computes them here without, so the
    two agree to rounding, not bit for bit. A limit equal to a recorded value (as
    ``start`` is) would make the test a coin toss on the CPU's rounding: without FMA
    (``NUMBA_CPU_NAME=generic``) the kernel's value at ``start`` came out above it.
    """
    values = np.unique(history[history >= start])
    gaps = np.flatnonzero(np.diff(values) > relative_gap * values[1:])
    assert gaps.size, "no gap between the recorded angles to put the limit in"
    return float(0.5 * (values[gaps[0]] + values[gaps[0] + 1]))


@pytest.mark.parametrize("dimension", [2, 3])
@pytest.mark.parametrize("limit", ["tau_max", "chi_max"])
def test_angle_limit_removes_exactly_the_beams_past_it(dimension, limit):
    steps = 30
    free = _shear_lattice(dimension)
    history = []
    for _ in range(steps):
        free.advance(1)
        shear, flex = _measures(free)
        history.append(shear if limit == "tau_max" else flex)
    history = np.array(history)
    assert free.state.alive.all()
    peak = history.max(axis=1)
    assert peak[-1] > peak[steps // 3] > 0, "the angles should grow with the load"
    threshold = _threshold_in_a_gap(history, float(peak[steps // 2]))
    first = int(np.flatnonzero(peak > threshold)[0])
    assert 0 < first < steps
    expected = np.flatnonzero(history[first] > threshold)

    limited = _shear_lattice(dimension, **{limit: threshold})
    limited.advance(first)
    assert limited.state.alive.all(), "nothing may break before the limit is passed"
    limited.advance(1)
    removed = np.flatnonzero(~limited.state.alive)
    np.testing.assert_array_equal(removed, expected)
    assert np.all(limited.state.broken_step[removed] == first)


def test_angle_limits_are_off_by_default_and_validated():
    from mesolab.lattice.material import TABLE_COLUMNS, material_table

    table = material_table([Material(), Material(tau_max=0.01, chi_max=0.02)])
    tau, chi = TABLE_COLUMNS.index("tau_max"), TABLE_COLUMNS.index("chi_max")
    assert np.isinf(table[0, tau]) and np.isinf(table[0, chi])
    assert table[1, tau] == 0.01 and table[1, chi] == 0.02
    with pytest.raises(ValueError, match="tau_max"):
        Material(tau_max=-1.0)
