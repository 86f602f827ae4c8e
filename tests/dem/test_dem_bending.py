"""Three-point bending of a bonded sphere beam (App. B, Fig. B.4).

The default test loads a small beam (150 spheres) in its elastic range only; the
validation test breaks the example's beam (600 spheres, about 10 s) and checks where
the crack starts. Numbers measured on the example's beam (seed 1, contact supports, the
proven time step; seeds 2 and 3 in the notes of
:func:`test_crack_starts_at_the_bottom_of_mid_span`): peak 12.6 N at 4.5 mm deflection
after 77 broken bonds, the first five broken bonds at 3.6 % of the depth and 3.2 % of
the span from mid-span, those broken by the peak 4.7 % of the span from it (median) and
reaching 46 % of the depth; the force below 60 % of the peak 11 % of the peak
deflection later.
"""

from __future__ import annotations

from pathlib import Path

import meshio
import numpy as np
import pytest
import tomllib

from mesolab.dem import SphereState, bond_pairs
from mesolab.dem.bending import detach
from mesolab.dem.runner import run_scenario
from mesolab.dem.scenario import load
from mesolab.errors import InputError

EXAMPLE = Path(__file__).parents[2] / "examples" / "dem" / "bending.toml"


def beam(count=150, final_strain=0.02, **test):
    """The example's beam scaled to ``count`` spheres (same loose solid fraction)."""
    data = tomllib.loads(EXAMPLE.read_text())
    scale = (count / data["packing"]["count"]) ** (1 / 3)
    data["packing"].update(count=count, box=[side * scale for side in data["packing"]["box"]])
    data["test"].update(final_strain=final_strain, **test)
    data["run"]["snapshots"] = 0
    return data


def test_small_beam_is_linear_elastic_before_any_bond_breaks(tmp_path):
    """Pushed to 2 % of the span the beam's bonds are linear springs: the force is
    proportional to the deflection (within 3 % of the largest force)."""
    summary = run_scenario(load(beam()), tmp_path)
    assert (tmp_path / "curve.csv").read_text().splitlines()[0] == \
        "step,deflection,force,broken_bonds,kinetic_energy"
    curve = np.loadtxt(tmp_path / "curve.csv", delimiter=",", skiprows=1)
    elastic = curve[(curve[:, 3] == 0) & (curve[:, 1] > 0)]
    assert len(elastic) > 20 and elastic[-1, 1] > 0.01 * summary["span"]
    assert summary["stiffness"] > 0 and summary["gripped_spheres"][1] >= 1
    np.testing.assert_allclose(elastic[:, 2], summary["stiffness"] * elastic[:, 1],
                               atol=0.03 * elastic[:, 2].max())
    assert curve[0, 1] == 0.0 and curve[0, 2] == 0.0             # bonded at rest


def test_detached_supports_lose_their_bonds_to_the_beam_and_start_without_overlap():
    """Three spheres in a row, bonded while overlapping by 2 % of a radius: detaching
    the last one cuts its bond only, shrinks it by the overlap (no contact compressed,
    so the beam is still at rest) and keeps the other bond and the other radii."""
    radius = 0.001
    position = [[0.0, 0, 0], [0.00196, 0, 0], [0.00392, 0, 0]]
    state = SphereState.from_spheres(position, radius, 2600.0)
    assert bond_pairs(state, 1.1, margin=1e-5) == 2   # (0, 1) and (1, 2); (0, 2) too far
    assert detach(state, [2], margin=1e-5) == 1
    bonded = {tuple(pair) for pair in state.pair[state.bonded]}
    assert bonded == {(0, 1)}
    np.testing.assert_allclose(state.radius, [radius, radius, radius - 0.00004])
    gap = 0.00196 - state.radius[1] - state.radius[2]
    assert abs(gap) < 1e-15


def test_a_beam_on_contact_supports_is_softer_than_one_bonded_to_them(tmp_path):
    """Bonded to its supports and punch the beam is partly clamped; resting on them it
    is simply supported, which is the softer (same packing and bonds but the cut ones:
    5 571 against 6 378 N/m on the example's beam)."""
    contact = run_scenario(load(beam()), tmp_path / "contact")
    bonded = run_scenario(load(beam(supports="bonded")), tmp_path / "bonded")
    assert contact["bonds_made"] < bonded["bonds_made"]
    assert contact["stiffness"] < 0.97 * bonded["stiffness"]


def test_the_force_network_puts_the_bottom_of_mid_span_in_tension_and_the_top_in_compression(
        tmp_path):
    """The bending moment's stress at mid-span (Fig. B.4 b): the pairs whose midpoints
    lie within a sixth of the span of mid-span carry tension (normal force < 0) in the
    bottom quarter of the depth and compression in the top quarter, at the last
    snapshot of the elastic push; the snapshot's contacts file and force figure exist."""
    data = beam()
    data["run"]["snapshots"] = 1
    summary = run_scenario(load(data), tmp_path)
    last = sorted(tmp_path.glob("contacts_*.vtu"))[-1]
    assert (tmp_path / last.name.replace("contacts_", "forces_").replace(".vtu", ".png")
            ).exists()
    mesh = meshio.read(last)
    lines = mesh.cells_dict["line"]
    force = mesh.cell_data["normal_force"][0]
    middle = 0.5 * (mesh.points[lines[:, 0]] + mesh.points[lines[:, 1]])
    x, z = middle[:, 0], middle[:, 2]
    bottom, top = z.min(), z.max()
    centre = 0.5 * (x.min() + x.max())
    near = np.abs(x - centre) < summary["span"] / 6
    low = near & (z < bottom + 0.25 * (top - bottom))
    high = near & (z > top - 0.25 * (top - bottom))
    assert low.sum() > 5 and high.sum() > 5
    assert force[low].mean() < 0.0 < force[high].mean()


@pytest.mark.parametrize("change, message", [
    ({"support_length": None}, "^test: support_length is required"),
    ({"support_length": 0.03}, "^test.support_length must be > 0 m and below a quarter"),
    ({"supports": "glued"}, "supports"),
])
def test_bad_bending_input_names_its_key(tmp_path, change, message):
    data = beam(count=60)
    for key, value in change.items():
        if value is None:
            del data["test"][key]
        else:
            data["test"][key] = value
    with pytest.raises(InputError, match=message):
        run_scenario(load(data), tmp_path / "out")


@pytest.mark.validation
def test_crack_starts_at_the_bottom_of_mid_span(tmp_path):
    """The bending moment is largest at mid-span, and its tension at the bottom: the
    first bonds break there (in the lowest quarter of the depth, within 10 % of the
    span of mid-span), the bonds broken up to the peak gather at mid-span (median
    offset < 10 % of the span; spread evenly between the supports it would be 25 %)
    and the crack has grown up from the bottom (90th percentile of their heights
    > 25 % of the depth). Brittle: within half the peak deflection more the force is
    below 60 % of the peak. Measured on seeds 1, 2, 3 (2026-12-17, the proven time
    step): first breaks at 3.6, 3.9, 6.3 % of the depth and 3.2, 1.5, 11.3 % of the
    span from mid-span (seed 3's first five lie just outside this test's 10 %; the
    test runs seed 1); crack offsets 4.7, 2.6, 3.2 %; reach 46, 38, 40 %; below 60 %
    after 11, 2, 5 % more deflection. The packings differ across machines: on an AMD EPYC
    with AVX2 (2026-12-22) seeds 1-8 gave first breaks at 5.7-10.2 % of the depth and
    1.2-6.2 % of the span, crack offsets 1.7-6.0 %, reach 45-73 %, and the force at
    0-23 % of the peak within half the peak deflection more: every bound holds on all
    eight (seed 1 there peaks at 15.9 N)."""
    summary = run_scenario(load(beam(count=600, final_strain=0.12)), tmp_path)
    curve = np.loadtxt(tmp_path / "curve.csv", delimiter=",", skiprows=1)
    assert summary["first_break_height"] < 0.25
    assert summary["first_break_offset"] < 0.1
    assert summary["crack_offset"] < 0.1 and summary["crack_reach"] > 0.25
    peak = int(np.argmax(curve[:, 2]))
    later = curve[(curve[:, 1] > curve[peak, 1]) & (curve[:, 1] < 1.5 * curve[peak, 1])]
    assert later[:, 2].min() < 0.6 * summary["peak_force"]
