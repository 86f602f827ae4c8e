"""The void automaton: kernel against the plain-Python reference, conservation,
reproducibility, no directional bias (Sect. A.2-A.3)."""

from __future__ import annotations

import numpy as np
import pytest
from silo_reference import cell_hash, reference_steps

from mesolab.errors import InputError
from mesolab.silo import _kernels, build_silo
from mesolab.silo.voids import FIG_A18, VoidAutomaton, make_rule


def small(dimension=2, grid=None, **extra):
    grid = grid or ("square" if dimension == 2 else "cubic")
    arguments = dict(dimension=dimension, grid=grid, cell=0.001, width=0.016, height=0.02,
                     hopper_angle=60, outlet=0.004)
    arguments.update(extra)
    return build_silo(**arguments)


def test_hash_matches_python():
    for seed, step, cell, stream in [(1, 0, 0, 0), (7, 123, 4567, 2), (2**40, 9, 10**6, 1)]:
        assert int(_kernels.cell_hash(seed, step, cell, stream)) == cell_hash(seed, step, cell,
                                                                              stream)


CASES = [
    dict(rule="A"), dict(rule="B"), dict(rule="C", probabilities=[0.15, 0.7, 0.15]),
    dict(rule="D"), dict(rule="B", disturbed=True), dict(rule="B", outflow_interval=3),
    dict(rule="B", dilatancy=5), dict(rule="B", rough=True), dict(grid="hexagonal"),
    dict(dimension=3, rule="B"), dict(dimension=3, rule="A"),
    dict(rule="B", inserts=[{"type": "wedge", "height": 0.012, "width": 0.006, "angle": 45}]),
]


@pytest.mark.parametrize("case", CASES, ids=[str(c) for c in CASES])
def test_kernel_matches_reference(case):
    case = dict(case)
    geometry = {}
    for key in ("dimension", "grid", "inserts"):
        if key in case:
            geometry[key] = case.pop(key)
    if case.pop("rough", False):
        geometry.update(rough_wall_width=0.004, rough_wall_mobility=0.3)
    if geometry.get("dimension") == 3:
        geometry.update(width=0.008, height=0.01)
    fast = VoidAutomaton(small(**geometry), seed=3, **case)
    slow = VoidAutomaton(small(**geometry), seed=3, **case)
    for _ in range(4):
        fast.advance(7)
        reference_steps(slow, 7)
        np.testing.assert_array_equal(fast.state, slow.state)
        np.testing.assert_array_equal(fast.flow, slow.flow)
    assert fast.discharged == slow.discharged > 0
    assert fast.created == slow.created


@pytest.mark.parametrize("case", [dict(rule="B"), dict(rule="D", dilatancy=20),
                                  dict(grid="hexagonal"), dict(dimension=3)])
def test_mass_is_conserved(case):
    case = dict(case)
    geometry = {k: case.pop(k) for k in ("dimension", "grid") if k in case}
    automaton = VoidAutomaton(small(**geometry), seed=5, **case)
    for _ in range(10):
        automaton.advance(25)
        assert automaton.in_silo + automaton.discharged == automaton.initial + automaton.created
    assert automaton.discharged > 0
    if case.get("dilatancy"):
        assert automaton.created > 0


def test_same_seed_same_flow_and_chunking_does_not_matter():
    one = VoidAutomaton(small(), seed=11)
    two = VoidAutomaton(small(), seed=11)
    other = VoidAutomaton(small(), seed=12)
    one.advance(40)
    for _ in range(8):
        two.advance(5)
    other.advance(40)
    np.testing.assert_array_equal(one.state, two.state)
    np.testing.assert_array_equal(one.flow, two.flow)
    assert not np.array_equal(one.flow, other.flow)


def test_symmetric_silo_gives_symmetric_mean_flow():
    """No directional bias: in a symmetric silo the flow map's left and right halves agree
    within statistical error, and the mean horizontal position of the moved particles is
    on the axis."""
    silo = build_silo(cell=0.001, width=0.04, height=0.06, hopper_angle=60, outlet=0.006)
    automaton = VoidAutomaton(silo, rule="B", seed=2)
    automaton.advance(1500)
    flow = automaton.flow.astype(float)
    x = silo.coordinates()[1]
    mean_x = (flow * x).sum() / flow.sum()
    spread = np.sqrt((flow * x**2).sum() / flow.sum())
    assert abs(mean_x) < 0.02 * spread
    left = flow[:, : flow.shape[1] // 2].sum()
    right = flow[:, flow.shape[1] - flow.shape[1] // 2:].sum()
    assert abs(left - right) / (left + right) < 0.02
    np.testing.assert_array_equal(silo.interior, silo.interior[:, ::-1])


def test_rules_and_probabilities_are_validated():
    with pytest.raises(InputError, match="sum to 1"):
        make_rule("square", "B", [0.3, 0.3, 0.3, 0.3, 0.3])
    with pytest.raises(InputError, match="5 values"):
        make_rule("square", "B", [0.5, 0.5])
    with pytest.raises(InputError, match="hexagonal"):
        make_rule("hexagonal", "B")
    assert make_rule("cubic", "B").weights.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(make_rule("cubic", "B").weights.reshape(5, 5),
                               FIG_A18 / FIG_A18.sum())


def test_diffusion_length_of_rules():
    """B = E[dx^2] / (2 E[dz]) in cells for the Sect. A.3 probability sets."""
    assert make_rule("square", "B", [0.3, 0.15, 0.1, 0.15, 0.3]).diffusion_length() == \
        pytest.approx(1.35)
    assert make_rule("square", "A", [0.45, 0.1, 0.45]).diffusion_length() == pytest.approx(0.45)
    assert make_rule("square", "C", [0.45, 0.1, 0.45]).diffusion_length() == pytest.approx(4.5)
