"""Tube inserts in 3D silos (thesis Sect. A.3, Fig. A.23): geometry, watertight walls,
mass conservation, and the turn from mass flow towards funnel flow."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mesolab.errors import InputError
from mesolab.silo import PRESETS, analysis, build_silo
from mesolab.silo.inserts import _segment_distance_3d
from mesolab.silo.voids import VoidAutomaton, flat_tables, make_rule

CELL = 0.001
#: a small 3D hopper silo; 31 cells across so that a layer of cells lies on the axis
#: (and cell centres sit on whole millimetres, so the perforated tube's radii 4 and
#: 6 mm fall on cell centres: the rounding ties that erase a 1-cell 2D wall at 2 mm)
SMALL = dict(cell=CELL, width=0.031, height=0.05, hopper_angle=60, outlet=0.006)
TUBES = {"type": "tubes", "angle": 70, "length": 0.03, "diameter": 0.006}
#: wide tubes over a wide outlet (in a wider silo): the square outlet's corners lie
#: outside the round tubes' walls, and without the closed floor 12 outlet cells take
#: material from outside the tubes (12 184 cells reachable below the mouths)
WIDE_TUBES = {"type": "tubes", "angle": 70, "length": 0.03, "diameter": 0.016}
PERFORATED = {"type": "perforated_tube", "diameter": 0.008, "hole_spacing": 0.015,
              "hole_size": 0.002}
HOLES = {**PERFORATED, "openings": "holes"}


def geometry_for(insert):
    """The small silo; tubes get an outlet as wide as they are (and room beside it)."""
    if insert["type"] != "tubes":
        return dict(SMALL)
    return {**SMALL, "outlet": insert["diameter"],
            "width": SMALL["width"] + (0.01 if insert["diameter"] > 0.01 else 0.0)}


def silo3d(insert, **geometry):
    return build_silo(dimension=3, inserts=[insert], **{**geometry_for(insert), **geometry})


def tube_axes(silo, insert):
    """Distance (m) to each tube's centre line and position along it, per tube."""
    z, y, x = silo.coordinates()
    angle = math.radians(insert["angle"])
    length = insert["length"]
    return [_segment_distance_3d(z, y, x, (length * math.sin(angle), 0.0,
                                           side * length * math.cos(angle)))
            for side in (-1.0, 1.0)]


def mouth_bottom(insert, thickness):
    """Height (m) of the lowest point of the tubes' open upper ends."""
    angle = math.radians(insert["angle"])
    radius = 0.5 * insert["diameter"]
    return insert["length"] * math.sin(angle) - (radius + thickness) * math.cos(angle)


def reachable(silo, rule="B"):
    """Cells a void can ever reach from the outlet (moves passable through solid cells
    as in :mod:`mesolab.silo.voids`, every interior cell taken as filled). Only these
    cells can ever receive a particle, whatever the random draws."""
    offsets, paths, _ = flat_tables(silo.interior.shape, silo.grid,
                                    make_rule(silo.grid, rule, None, silo.cell))
    solid = ~silo.interior.ravel()
    seen = np.zeros(solid.size, bool)
    seen[silo.outlet] = True
    front = silo.outlet
    while front.size:  # every move rises one layer: the search ends at the top
        found = []
        for k in range(offsets.shape[1]):
            source = front + offsets[0, k]
            passable = np.zeros(front.size, bool)
            for path in range(2):
                free = np.ones(front.size, bool)
                for offset in paths[0, k, path]:
                    if offset:
                        free &= ~solid[front + offset]
                passable |= free
            found.append(source[passable & ~solid[source]])
        front = np.unique(np.concatenate(found))
        front = front[~seen[front]]
        seen[front] = True
    return seen.reshape(silo.interior.shape)


# --------------------------------------------------------------------------- geometry

@pytest.mark.parametrize("insert", [TUBES, WIDE_TUBES])
def test_tube_axis_open_walls_solid_and_round(insert):
    silo = silo3d(insert)
    plain = build_silo(dimension=3, **geometry_for(insert))
    radius, thickness = 0.5 * insert["diameter"], 2 * CELL
    z, y, x = silo.coordinates()
    axes = tube_axes(silo, insert)
    inside_any = np.zeros_like(silo.interior)
    for distance, along in axes:
        inside_any |= (distance < radius) & (along <= 1.0)
    for distance, along in axes:
        # the cell nearest each point of the centre line is open
        for t in np.linspace(0.1, 0.95, 12):
            nearest = np.unravel_index(np.argmin(np.where(
                np.abs(along - t) < 0.05, distance, np.inf)), distance.shape)
            assert silo.interior[nearest], t
        # the wall band (away from its digitised edges and the other tube) is solid
        band = (distance > radius + 0.3 * CELL) & (distance < radius + thickness - 0.3 * CELL) \
            & (along > 0) & (along < 1) & plain.interior & ~inside_any
        assert band.sum() > 100
        assert not silo.interior[band].any()
        # round, not square: a mid-height layer cuts the open tube in an ellipse of
        # area pi r^2 / sin(angle) (a square tube would give 4 r^2 / sin(angle))
        layer = int(np.argmin(np.abs(z[:, 0, 0] - 0.5 * insert["length"] *
                                     math.sin(math.radians(insert["angle"])))))
        open_cells = np.count_nonzero(silo.interior[layer] & (distance[layer] < radius + CELL)
                                      & (along[layer] <= 1.0))
        expected = math.pi * radius ** 2 / math.sin(math.radians(insert["angle"])) / CELL ** 2
        assert open_cells == pytest.approx(expected, rel=0.15)
    # beside and between the tubes below their mouths the fill is kept (it is the dead
    # zone that turns the flow into funnel flow), walled off from the tubes
    below = z < mouth_bottom(insert, thickness)
    stored = plain.interior & below & ~inside_any & silo.interior
    assert stored.sum() > 0.3 * np.count_nonzero(plain.interior & below)


def test_outlet_lies_inside_the_tubes():
    for insert in (TUBES, WIDE_TUBES):
        silo = silo3d(insert)
        inside = np.zeros(silo.interior.size, bool)
        for distance, along in tube_axes(silo, insert):
            inside |= ((distance < 0.5 * insert["diameter"]) & (along <= 1.0)).ravel()
        assert silo.outlet.size > 0 and inside[silo.outlet].all()


@pytest.mark.parametrize("insert", [TUBES, PERFORATED, HOLES])
def test_section_through_the_axis_is_the_2d_insert(insert):
    # with walls >= 2 cells (the 3D minimum) the 2D insert is drawn the same way
    insert = {**insert, "thickness": 2 * CELL}
    three = silo3d(insert)
    # the 2D insert has no windows to choose: 3D-only keys are refused in 2D
    flat = {key: value for key, value in insert.items()
            if key not in ("openings", "holes_per_level")}
    two = build_silo(dimension=2, inserts=[flat], **geometry_for(insert))
    middle = three.interior.shape[1] // 2
    assert three.coordinates()[1][0, middle, 0] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_array_equal(three.interior[:, middle, :], two.interior)


def test_azimuth_turns_the_tubes_about_the_axis():
    along_x = silo3d(TUBES)
    along_y = silo3d({**TUBES, "azimuth": 90})
    # the square silo is symmetric under swapping x and y: the y-z tubes are the x-z
    # tubes transposed
    np.testing.assert_array_equal(along_y.interior, along_x.interior.transpose(0, 2, 1))


def test_perforated_tube_is_round_with_rings_or_holes():
    rings, holes = silo3d(PERFORATED), silo3d(HOLES)
    plain = build_silo(dimension=3, **geometry_for(PERFORATED))
    z, y, x = rings.coordinates()
    radial = np.hypot(x, y)
    radius = 0.5 * PERFORATED["diameter"]
    wall = (radial > radius + 0.3 * CELL) & (radial < radius + 2 * CELL - 0.3 * CELL)
    phase = np.mod(z, PERFORATED["hole_spacing"])
    opening = (z > PERFORATED["hole_spacing"]) & (phase < PERFORATED["hole_size"])
    closed = wall & plain.interior & ~opening & (z < SMALL["height"])
    assert closed.sum() > 100
    assert not rings.interior[closed].any() and not holes.interior[closed].any()
    # round: just beyond the wall band everything is fill (a square tube's corners are not)
    beyond = plain.interior & (radial > radius + 2.3 * CELL)
    assert rings.interior[beyond].all() and holes.interior[beyond].all()
    ring_cells = wall & plain.interior & opening
    assert rings.interior[ring_cells].all()
    # holes: four windows of hole_size across, facing +-x and +-y, the rest closed
    # (centres on a window's edge count in: 1 mm off the axis for a 2 mm window)
    edge = 0.5 * PERFORATED["hole_size"] + 1e-9
    window = (np.abs(y) <= edge) | (np.abs(x) <= edge)
    assert holes.interior[ring_cells & window].all()
    assert not holes.interior[ring_cells & ~window].any()
    # inside: the open tube section is a disc of area pi r^2 (a square tube, 4 r^2,
    # would have all its cells within 1.5 cells of the circle)
    layer = int(np.argmin(np.abs(z[:, 0, 0] - 0.7 * PERFORATED["hole_spacing"])))
    open_cells = np.count_nonzero(rings.interior[layer] & (radial[layer] < radius + 1.5 * CELL))
    assert open_cells == pytest.approx(math.pi * radius ** 2 / CELL ** 2, rel=0.15)


@pytest.mark.parametrize("insert, key, value", [
    (TUBES, "azimuth", "x"), (PERFORATED, "openings", "slots"),
    (HOLES, "holes_per_level", 0), (HOLES, "holes_per_level", 2.5)])
def test_bad_3d_options_raise_one_line_input_errors(insert, key, value):
    with pytest.raises(InputError, match=f"silo.inserts.{key}") as error:
        silo3d({**insert, key: value})
    assert "\n" not in str(error.value)


def test_azimuth_is_3d_only():
    with pytest.raises(InputError, match="silo.inserts.azimuth is for 3D"):
        build_silo(dimension=2, inserts=[{**TUBES, "azimuth": 90}], **SMALL)


# ------------------------------------------------------------- watertight, conservation

@pytest.mark.parametrize("insert", [TUBES, WIDE_TUBES])
def test_no_void_can_reach_the_fill_outside_the_tubes_below_their_mouths(insert):
    silo = silo3d(insert)
    inside = np.zeros_like(silo.interior)
    for distance, along in tube_axes(silo, insert):
        inside |= (distance < 0.5 * insert["diameter"]) & (along <= 1.0)
    below = silo.coordinates()[0] < mouth_bottom(insert, 2 * CELL)
    reached = reachable(silo)
    assert reached[inside & below].sum() > 50         # the tubes themselves carry voids
    assert not reached[~inside & below].any()


@pytest.mark.parametrize("insert", [PERFORATED, HOLES])
def test_perforated_tube_drains_the_fill_only_through_its_openings(insert):
    silo = silo3d(insert)
    z, y, x = silo.coordinates()
    outside = np.hypot(x, y) >= 0.5 * insert["diameter"]
    reached = reachable(silo)
    assert not reached[outside & (z < insert["hole_spacing"])].any()
    assert reached[outside & (z > insert["hole_spacing"] + insert["hole_size"])].sum() > 100


@pytest.mark.parametrize("insert", [TUBES, WIDE_TUBES, PERFORATED, HOLES],
                         ids=["tubes", "wide_tubes", "rings", "holes"])
def test_short_3d_discharge_conserves_mass_and_moves_only_reachable_cells(insert):
    silo = silo3d(insert)
    automaton = VoidAutomaton(silo, "B", seed=2)
    for _ in range(6):
        automaton.advance(30)
        assert automaton.in_silo + automaton.discharged == automaton.initial
    assert automaton.discharged > 0
    moved = automaton.flow > 0
    assert not (moved & ~reachable(silo)).any()
    if insert["type"] == "tubes":
        below = silo.coordinates()[0] < mouth_bottom(insert, 2 * CELL)
        inside = np.zeros_like(moved)
        for distance, along in tube_axes(silo, insert):
            inside |= (distance < 0.5 * insert["diameter"]) & (along <= 1.0)
        assert moved[inside].any() and not moved[below & ~inside].any()


# ---------------------------------------------------------------------------- physics

COARSE = 0.003  # 3 mm cubes: the 3D laboratory mass-flow silo in about 70 000 cells


def coarse_fractions(inserts=None):
    silo = build_silo(dimension=3, **PRESETS["mass_flow"], cell=COARSE, inserts=inserts)
    automaton = VoidAutomaton(silo, "B", seed=1)
    while automaton.discharged < automaton.initial / 3 and automaton.step < 20000:
        automaton.advance(100)
    return analysis.moved_fractions(automaton.flow, silo.region_masks())


@pytest.fixture(scope="module")
def plain_mass_flow():
    return coarse_fractions()


def test_3d_inclined_tubes_turn_mass_flow_into_funnel_flow(plain_mass_flow):
    """Sect. A.3: two inclined tubes over the outlet promote funnel flow. Measured
    (seeds 1-3 alike to 0.003): hopper wall 0.996 -> 0.019, wall 0.976 -> 0.646;
    2 mm cubes: 0.995 -> 0.018, 0.983 -> 0.615."""
    assert analysis.flow_type(plain_mass_flow) == "mass"
    tubes = coarse_fractions([{"type": "tubes", "angle": 80, "length": 0.12,
                               "diameter": 0.01}])
    assert analysis.flow_type(tubes) == "funnel"
    assert tubes["hopper_wall"] < 0.5 * plain_mass_flow["hopper_wall"]


@pytest.mark.parametrize("openings", ["rings", "holes"])
def test_3d_perforated_tube_pushes_mass_flow_towards_funnel_flow(plain_mass_flow, openings):
    """Sect. A.3: a perforated emptying tube promotes funnel flow. In 3D at 3 mm the
    hopper-wall zone stagnates (0.996 -> 0.39 rings, 0.37 holes) but the bin-wall zone
    above the openings still moves (wall 0.976 -> 0.85 / 0.84), so the silo is only
    on the way to funnel flow (the 2D silo at 1 mm reaches it); with 2 mm cubes the
    wall fraction is 0.82 (rings) and 0.76 (holes, funnel)."""
    tube = coarse_fractions([{"type": "perforated_tube", "diameter": 0.012,
                              "hole_spacing": 0.08, "hole_size": 2 * COARSE,
                              "openings": openings}])
    assert tube["hopper_wall"] < 0.5 * plain_mass_flow["hopper_wall"]
    assert tube["wall"] < plain_mass_flow["wall"] - 0.08


def test_2d_perforated_tube_keeps_its_wall_when_the_radius_falls_on_cell_centres():
    # the mass-flow silo at 2 mm has 45 columns, so the 12 mm tube's inner radius lies
    # on a column of cell centres; round-off used to put it outside the one-cell wall
    # band, leaving no wall at all (and mass flow)
    insert = {"type": "perforated_tube", "diameter": 0.012, "hole_spacing": 0.08}
    plain = build_silo(dimension=2, **{**PRESETS["mass_flow"], "cell": 0.002})
    tube = build_silo(dimension=2, inserts=[insert], **{**PRESETS["mass_flow"], "cell": 0.002})
    x = tube.coordinates()[1]
    wall = plain.interior & ~tube.interior
    assert wall.sum() > 0
    # on both sides, 6 mm from the axis, below the first opening
    band = wall & (np.abs(np.abs(x) - 0.006) < 1e-6)
    assert (band & (x > 0)).any() and (band & (x < 0)).any()


def test_scenario_schema_takes_the_3d_insert_options():
    from mesolab.silo.scenario import load

    base = {"silo": {"dimension": 3, "grid": "cubic", "preset": "mass_flow", "cell": 0.003},
            "automaton": {"model": "voids", "rule": "B", "seed": 1},
            "run": {"steps": 10}}
    tubes = {"type": "tubes", "angle": 80, "length": 0.12, "diameter": 0.01, "azimuth": 90}
    holes = {"type": "perforated_tube", "diameter": 0.012, "openings": "holes",
             "holes_per_level": 6}
    for insert in (tubes, holes):
        scenario = load({**base, "silo": {**base["silo"], "inserts": [insert]}})
        assert scenario.silo.inserts[0].model_dump(exclude_none=True) == insert
    with pytest.raises(InputError, match="openings"):
        load({**base, "silo": {**base["silo"], "inserts": [{**holes, "openings": "slots"}]}})
