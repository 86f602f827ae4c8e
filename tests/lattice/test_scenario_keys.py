"""Keys of [specimen], [material], [phases.*], [aggregates], [nonlocal] and [output] that
the scenario would accept and never read, and values that another table makes
meaningless, are refused at parse time with one line naming the key
(mesolab.lattice.scenario.check_keys)."""

from __future__ import annotations

import numpy as np
import pytest

from mesolab.config import tomllib  # tomli before Python 3.11
from mesolab.errors import InputError
from mesolab.lattice.scenario import parse_scenario

BENDING = '[loading]\ntest = "three_point_bending"\ndepth = 0.08\n'


def parse(text: str):
    return parse_scenario(tomllib.loads(text))


REFUSED = [
    # 2D beams have no twist term: k_t is read by the 3D kernels only
    ("[material]\nk_t = 0.3", "material.k_t applies only to 3D specimens"),
    ('[phases]\npreset = "three-phase"\n[phases.matrix]\nk_t = 0.1',
     "phases.matrix.k_t applies only to 3D specimens"),
    # r_max and min_angle are the grid mesh's rule; Delaunay does not read them
    ("[specimen]\nr_max = 2.5", "specimen.r_max applies only to specimen.mesh = 'grid'"),
    ("[specimen]\nmin_angle = 30", "specimen.min_angle applies only to specimen.mesh"),
    # irregularity 0: no jitter, the seed changes nothing
    ("[specimen]\nirregularity = 0\nseed = 5", "specimen.seed has no effect"),
    # 2D turns in-plane about +z whatever the axis: -z turned the other way than asked
    ("[specimen]\nrotation = { axis = [0, 0, -1], angle = 30 }",
     "specimen.rotation.axis must be [0, 0, 1]"),
    ("[specimen]\nrotation = { axis = [1, 0, 0], angle = 30 }",
     "specimen.rotation.axis must be [0, 0, 1]"),
    ("[specimen]\ndimension = 3\ncell = 0.005\nrotation = { axis = [0, 0, 0], angle = 30 }",
     "specimen.rotation.axis must be a non-zero vector"),
    # fracture off: no limit is ever compared, no beam removed
    ("[material]\neps_max = 0.002\n[loading]\nfracture = false",
     "material.eps_max is a fracture limit"),
    ("[material]\ntau_max = 0.01\n[loading]\nfracture = false",
     "material.tau_max is a fracture limit"),
    ('[phases]\npreset = "three-phase"\n[phases.bond]\nchi_max = 0.01\n'
     '[loading]\nfracture = false', "phases.bond.chi_max is a fracture limit"),
    ("[nonlocal]\nlength = 0.002\n[loading]\nfracture = false",
     "[nonlocal] decides which beams break"),
    # strain-map settings without strain maps, and a 3D face in 2D
    ("[output]\nstrain_map_spacing = 0.002", "output.strain_map_spacing applies only with"),
    ("[output]\nstrain_map_png = true", "output.strain_map_png applies only with"),
    ('[output]\nstrain_map_every = 10\nstrain_map_face = "z+"',
     "output.strain_map_face applies only to 3D specimens"),
    # explicit notches replace the derived one, the only reader of notch_depth
    (BENDING + "notch_depth = 0.01\n[specimen]\ncell = 0.002\n"
     "notches = [{ x = 0.14, y = 0.0, width = 0.003, depth = 0.02 }]",
     "loading.notch_depth has no effect when specimen.notches is given"),
    # a derived notch through the beam, or wider than it
    (BENDING + "notch_depth = 0.09\n[specimen]\ncell = 0.002",
     "loading.notch_depth must be < the beam depth loading.depth = 0.08 m (got 0.09)"),
    (BENDING + "notch_width = 0.5\n[specimen]\ncell = 0.002",
     "loading.notch_width must be < the beam length"),
    ('[loading]\ntest = "nooru_mohamed"\npath = "4a"\nnotch_width = 0.3\n'
     "[specimen]\ncell = 0.004", "loading.notch_width must be < the side 0.2 m"),
    # a specimen notch deeper than the specimen: refused with the scenario, not later
    # when the lattice is built (after the output folder was prepared)
    ("[specimen]\nnotches = [{ x = 0.0, y = 0.05, width = 0.002, depth = 0.2 }]",
     "specimen.notches[0].depth must be < the specimen side 0.1 m (got 0.2)"),
    ("[specimen]\nnotches = [{ x = 0.03, y = 0.05, width = 0.002, depth = 0.01 }]",
     "specimen.notches[0] anchor [0.03, 0.05] must lie on a face"),
    # d_max above the sieve curve's top size was cut to it silently
    ('[phases]\npreset = "three-phase"\n[aggregates]\ngrading = "fig5.17"\nd_max = 0.016',
     "aggregates.d_max must be <= the top size 0.008 m of grading 'fig5.17' (got 0.016)"),
]


@pytest.mark.parametrize(("text", "message"), REFUSED, ids=[m for _, m in REFUSED])
def test_a_key_that_would_do_nothing_is_refused(text, message):
    with pytest.raises(InputError) as error:
        parse(text)
    assert message in str(error.value)
    assert "\n" not in str(error.value)


ACCEPTED = [
    "[specimen]\ndimension = 3\ncell = 0.005\n[material]\nk_t = 0.3",
    '[specimen]\nmesh = "grid"\nr_max = 2.0\nmin_angle = 25',
    "[specimen]\nirregularity = 0",  # the default seed is not judged
    "[specimen]\nrotation = { axis = [0, 0, 1], angle = 30 }",
    "[specimen]\nrotation = { angle = 30 }",
    "[specimen]\ndimension = 3\ncell = 0.005\nrotation = { axis = [1, 0, 0], angle = 30 }",
    "[material]\np_compression = 0.2\n[loading]\nfracture = false",  # a stiffness
    "[material]\neps_max = 0.002\ntau_max = 0.01",
    # a preset's k_t (3D values) is not the user's to judge in 2D
    '[phases]\npreset = "three-phase"\n[phases.matrix]\neps_min = 0.001',
    "[nonlocal]\nlength = 0.002",
    "[output]\nstrain_map_every = 10\nstrain_map_spacing = 0.002\nstrain_map_png = true",
    '[specimen]\ndimension = 3\ncell = 0.005\n[output]\nstrain_map_every = 10\n'
    'strain_map_face = "x+"',
    BENDING + "notch_width = 0.004\n[specimen]\ncell = 0.002\n"
    "notches = [{ x = 0.14, y = 0.0, width = 0.003, depth = 0.02 }]",
    '[phases]\npreset = "three-phase"\n[aggregates]\ngrading = "fig5.17"\nd_max = 0.008',
    '[phases]\npreset = "three-phase"\n[aggregates]\ngrading = "fuller"\nd_max = 0.016',
]


@pytest.mark.parametrize("text", ACCEPTED)
def test_keys_that_are_read_are_accepted(text):
    parse(text)


def test_a_nonlocal_radius_that_reaches_no_neighbour_is_refused(tmp_path):
    """Every beam's mean would be its own strain: the local rule, silently."""
    from mesolab.lattice.runner import LatticeRun

    scenario = parse("[specimen]\nsize = [0.01, 0.01]\ncell = 0.002\n"
                     "[nonlocal]\nlength = 1e-6")
    with pytest.raises(InputError, match="reaches no other beam's centre"):
        LatticeRun(scenario, tmp_path, quiet=True)
    far = parse("[specimen]\nsize = [0.01, 0.01]\ncell = 0.002\n[nonlocal]\nlength = 0.002")
    LatticeRun(far, tmp_path, quiet=True)


def test_another_grading_than_the_presets_drops_the_presets_diameter_range():
    """phases.preset = "two-phase" (fig5.17, 2-8 mm) with grading = "gravel" cut gravel's
    2-16 mm to 8 mm silently: the preset's d_max was merged in."""
    from mesolab.specimen.grading import aggregate_diameters, make_grading

    base = {"specimen": {"dimension": 2, "size": [0.1, 0.1], "cell": 0.002},
            "phases": {"preset": "two-phase"},
            "loading": {"test": "tension"}}
    gravel = parse_scenario({**base, "aggregates": {"grading": "gravel", "fraction": 0.3}})
    assert gravel.aggregates.d_max is None and gravel.aggregates.d_min == 0.002
    top = make_grading("gravel").d_max
    assert top > 0.008
    diameters = aggregate_diameters("gravel", [0.1, 0.1], 0.3, np.random.default_rng(1),
                                    d_min=0.002, d_max=gravel.aggregates.d_max)
    assert diameters.max() > 0.008       # the curve's coarse part is there
    same = parse_scenario({**base, "aggregates": {"grading": "fig5.17", "fraction": 0.3}})
    assert same.aggregates.d_max == 0.008
    given = parse_scenario({**base, "aggregates": {"grading": "gravel", "fraction": 0.3,
                                                   "d_max": 0.008}})
    assert given.aggregates.d_max == 0.008
