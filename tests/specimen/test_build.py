import numpy as np
import pytest

from mesolab.errors import InputError
from mesolab.specimen.build import SpecimenConfig, build_specimen, flaw_box, notch_box


def _beams_through_box(position, beams, lower, upper, samples=41):
    """Beams with a point strictly inside the box, by sampling each segment."""
    t = np.linspace(0.0, 1.0, samples)[:, None, None]
    points = position[beams[:, 0]][None] * (1 - t) + position[beams[:, 1]][None] * t
    margin = 1e-12
    return np.all((points > lower + margin) & (points < upper - margin), axis=2).any(axis=0)


@pytest.mark.parametrize("dimension,mesh", [(2, "delaunay"), (2, "grid"), (3, "delaunay"),
                                            (3, "grid")])
def test_meshes_have_no_duplicate_self_or_short_beams_and_stay_in_the_box(dimension, mesh):
    cell = 0.002 if dimension == 2 else 0.004
    config = SpecimenConfig(dimension=dimension, size=[0.02] * dimension, cell=cell,
                            mesh=mesh, seed=2)
    specimen = build_specimen(config)
    beams = specimen.beams
    assert len(np.unique(np.sort(beams, axis=1), axis=0)) == len(beams)
    assert np.all(beams[:, 0] != beams[:, 1])
    length = np.linalg.norm(specimen.position[beams[:, 1]] - specimen.position[beams[:, 0]],
                            axis=1)
    # grid.MIN_SPACING thins points closer than 0.25 g
    assert length.min() >= 0.25 * cell
    assert specimen.position.min() >= 0.0
    assert np.all(specimen.position <= np.asarray(config.size))
    # every node carries a beam (orphans are dropped)
    assert np.array_equal(np.unique(beams), np.arange(len(specimen.position)))


def test_notches_remove_exactly_the_beams_through_them_2d_and_3d():
    config = SpecimenConfig(dimension=2, size=[0.04, 0.04], cell=0.002, seed=1,
                            notches=[{"x": 0.0, "y": 0.02, "width": 0.004, "depth": 0.01}])
    uncut = build_specimen(config.model_copy(update={"notches": []}))
    cut = build_specimen(config)
    lower, upper = notch_box(config.notches[0], 0, config.size)
    np.testing.assert_allclose([lower[1], upper[0], upper[1]], [0.018, 0.01, 0.022])
    assert not _beams_through_box(cut.position, cut.beams, lower, upper).any()
    crossing = _beams_through_box(uncut.position, uncut.beams, lower, upper)
    assert crossing.sum() > 10 and len(cut.beams) == len(uncut.beams) - crossing.sum()

    config3 = SpecimenConfig(dimension=3, size=[0.03] * 3, cell=0.003, seed=1,
                             notches=[{"x": 0.015, "y": 0.015, "z": 0.0, "width": 0.004,
                                       "depth": 0.01, "length": 0.01}])
    lower, upper = notch_box(config3.notches[0], 0, config3.size)
    # on the z = 0 face: depth along z, width along x, length along y
    np.testing.assert_allclose([lower[0], upper[0], lower[1], upper[1], upper[2]],
                               [0.013, 0.017, 0.01, 0.02, 0.01])
    cut3 = build_specimen(config3)
    assert not _beams_through_box(cut3.position, cut3.beams, lower, upper).any()


@pytest.mark.parametrize("notch,text", [
    ({"x": 0.0, "y": 0.02, "z": 0.01, "width": 0.004, "depth": 0.01}, "z apply to 3D"),
    ({"x": 0.0, "y": 0.02, "length": 0.01, "width": 0.004, "depth": 0.01},
     "length apply to 3D"),
])
def test_3d_only_notch_keys_in_2d_are_refused_not_ignored(notch, text):
    # before: z and length were dropped without a word, the notch cut as if absent
    config = SpecimenConfig(dimension=2, size=[0.04, 0.04], cell=0.002, notches=[notch])
    with pytest.raises(InputError, match=text):
        build_specimen(config)


def test_3d_notch_longer_than_the_specimen_is_refused_not_clipped():
    # before: a 50 mm notch centred 15 mm into a 30 mm side was cut 30 mm long, silently
    config = SpecimenConfig(dimension=3, size=[0.03] * 3, cell=0.003, seed=1,
                            notches=[{"x": 0.015, "y": 0.015, "z": 0.0, "width": 0.004,
                                      "depth": 0.01, "length": 0.05}])
    with pytest.raises(InputError, match=r"length 0\.05 m .* sticks out .* along y"):
        build_specimen(config)


@pytest.mark.parametrize("dimension", [2, 3])
def test_interior_flaw_removes_exactly_the_beams_through_it(dimension):
    # Sect. 4.9.3's "small imperfection in the middle": a box inside the specimen
    side, cell = (0.04, 0.002) if dimension == 2 else (0.03, 0.003)
    flaw = {"centre": [side / 2] * dimension, "size": [0.01, 0.001, 0.01][:dimension]}
    config = SpecimenConfig(dimension=dimension, size=[side] * dimension, cell=cell,
                            seed=1, flaws=[flaw])
    uncut = build_specimen(config.model_copy(update={"flaws": []}))
    cut = build_specimen(config)
    lower, upper = flaw_box(config.flaws[0], 0, config.size)
    np.testing.assert_allclose(upper - lower, flaw["size"])
    assert not _beams_through_box(cut.position, cut.beams, lower, upper).any()
    crossing = _beams_through_box(uncut.position, uncut.beams, lower, upper)
    # a slit one cell thin still cuts every beam that crosses its plane within it
    assert crossing.sum() >= 3 and len(cut.beams) == len(uncut.beams) - crossing.sum()


@pytest.mark.parametrize("flaw,text", [
    ({"centre": [0.02, 0.02, 0.02], "size": [0.01, 0.001]}, r"centre must have 2 entries"),
    ({"centre": [0.02, 0.02], "size": [0.01, 0.0]}, r"size must be > 0 m"),
    ({"centre": [0.038, 0.02], "size": [0.01, 0.001]}, r"must lie inside the specimen"),
])
def test_bad_flaw_is_refused_with_its_key(flaw, text):
    config = SpecimenConfig(dimension=2, size=[0.04, 0.04], cell=0.002, flaws=[flaw])
    with pytest.raises(InputError, match=r"specimen\.flaws\[0\]" + ".*" + text):
        build_specimen(config)
