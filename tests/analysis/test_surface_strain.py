"""Surface strain maps of simulated specimens in the DIC format (Fig. 5.31)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mesolab.analysis.surface_strain import (
    FACES,
    face_nodes,
    load_map,
    plot_side_by_side,
    surface_strain_map,
    write_strain_map,
)
from mesolab.dic import flags as flag_codes
from mesolab.errors import InputError


def _cloud(count=2500, size=(0.05, 0.04), seed=0):
    """Random nodes over a rectangle, m (a lattice's nodes are no more regular)."""
    rng = np.random.default_rng(seed)
    return rng.random((count, 2)) * np.asarray(size)


def test_affine_field_gives_the_exact_uniform_strain():
    initial = _cloud()
    gradient = np.array([[8e-4, 3e-4], [-1e-4, -2.5e-4]])  # dU_i/dX_j, specimen axes
    displacement = initial @ gradient.T + np.array([2e-5, -7e-6])
    surface = surface_strain_map(initial, displacement, 0.002)
    strain = surface.result.strain
    assert np.all(surface.result.displacement.flags == flag_codes.OK)
    # x right, y down (DIC image axes): exx, eyy unchanged, exy changes sign
    np.testing.assert_allclose(strain.exx, 8e-4, rtol=0, atol=1e-14)
    np.testing.assert_allclose(strain.eyy, -2.5e-4, rtol=0, atol=1e-14)
    np.testing.assert_allclose(strain.exy, -0.5 * (3e-4 - 1e-4), rtol=0, atol=1e-14)
    # the displacement of every grid point is the field at its position (px, v down)
    d = surface.result.displacement
    x, y = np.meshgrid(surface.x, surface.y)
    exact = np.stack((x, y), axis=-1) @ gradient.T + np.array([2e-5, -7e-6])
    np.testing.assert_allclose(d.u * surface.pixel_size, exact[..., 0], atol=1e-15)
    np.testing.assert_allclose(-d.v * surface.pixel_size, exact[..., 1], atol=1e-15)
    # the gauge follows the DIC definition (window - 1) step + subset, in px
    assert strain.gauge == (5 - 1) * d.grid.step + d.grid.subset


@pytest.mark.parametrize("angle", [1e-3, 0.3])
def test_rigid_rotation(angle):
    initial = _cloud(seed=1)
    c, s = np.cos(angle), np.sin(angle)
    centre = np.array([0.02, 0.015])
    rotated = (initial - centre) @ np.array([[c, -s], [s, c]]).T + centre
    small = surface_strain_map(initial, rotated - initial, 0.002).result.strain
    green = surface_strain_map(initial, rotated - initial, 0.002,
                               measure="green-lagrange").result.strain
    # small strain of a rotation: exx = eyy = cos - 1 (second order), exy = 0
    np.testing.assert_allclose(small.exx, c - 1.0, atol=1e-12)
    np.testing.assert_allclose(small.eyy, c - 1.0, atol=1e-12)
    np.testing.assert_allclose(small.exy, 0.0, atol=1e-12)
    # Green-Lagrange is exactly zero for any rotation
    for component in (green.exx, green.eyy, green.exy):
        np.testing.assert_allclose(component, 0.0, atol=1e-12)


def test_three_dimensional_faces_map_their_own_axes():
    rng = np.random.default_rng(2)
    size = np.array([0.03, 0.02, 0.04])
    initial = rng.random((12000, 3)) * size
    # snap a layer onto each face, as the specimen generator does
    for axis in range(3):
        initial[initial[:, axis] < 0.05 * size[axis], axis] = 0.0
        initial[initial[:, axis] > 0.95 * size[axis], axis] = size[axis]
    gradient = np.diag([4e-4, -1e-4, 9e-4])
    displacement = initial @ gradient.T

    def strain(face, component):
        result = surface_strain_map(initial, displacement, 0.002, face=face,
                                    depth=1e-9).result
        values = getattr(result.strain, component)
        assert np.isfinite(values).mean() > 0.9  # sparse face: a few subsets too empty
        return values[np.isfinite(values)]

    np.testing.assert_allclose(strain("y-", "exx"), 4e-4, atol=1e-13)  # x right
    np.testing.assert_allclose(strain("y-", "eyy"), 9e-4, atol=1e-13)  # z up
    np.testing.assert_allclose(strain("x+", "exx"), -1e-4, atol=1e-13)  # y right
    np.testing.assert_allclose(strain("z+", "eyy"), -1e-4, atol=1e-13)  # y up
    # only nodes of the face are used, and the face is seen from outside
    nodes = face_nodes(initial, "y-", 1e-9)
    assert np.all(initial[nodes, 1] == 0.0)
    for face, (right, up) in FACES.items():
        # right x up points out of the specimen, at the viewer
        outward = np.zeros(3)
        outward["xyz".index(face[0])] = 1.0 if face[1] == "+" else -1.0
        np.testing.assert_array_equal(np.cross(right, up), outward)


def test_points_without_nodes_are_flagged_not_made_up():
    initial = _cloud(4000)
    hole = np.linalg.norm(initial - [0.025, 0.02], axis=1) < 0.008
    initial = initial[~hole]
    surface = surface_strain_map(initial, np.zeros_like(initial), 0.002, subset=0.004)
    d = surface.result.displacement
    x, y = np.meshgrid(surface.x, surface.y)
    inside = np.hypot(x - 0.025, y - 0.02) < 0.004
    assert inside.any()
    assert np.all(d.flags[inside] == flag_codes.OUTSIDE)
    assert np.all(np.isnan(d.u[inside]) & np.isnan(surface.result.strain.exx[inside]))
    assert np.all(surface.nodes[inside] < 6)


def test_bad_input_is_one_input_error():
    initial = _cloud(200)
    with pytest.raises(InputError, match="spacing"):
        surface_strain_map(initial, initial * 0, -1.0)
    with pytest.raises(InputError, match="whole number of pixels"):
        surface_strain_map(initial, initial * 0, 0.002, pixel_size=0.00015)
    with pytest.raises(InputError, match="displacement"):
        surface_strain_map(initial, initial[:10] * 0, 0.002)
    with pytest.raises(InputError, match="face"):
        surface_strain_map(initial, initial * 0, 0.002, face="y-")
    with pytest.raises(InputError, match="measure"):
        surface_strain_map(initial, initial * 0, 0.002, measure="log")


def _dic_files(folder):
    """A real ``mesolab dic`` result of a small translated speckle, for the format."""
    from mesolab.dic import Settings, analyse_pair, synthetic
    from mesolab.dic.output import write_csv, write_npz

    pattern = synthetic.SpecklePattern((96, 96), size=4.0, seed=3)
    reference = synthetic.render(pattern, (96, 96), supersample=1)
    deformed = synthetic.fourier_shift(reference, 0.3, -0.2)
    result = analyse_pair(reference, deformed, Settings(subset=21, step=8))
    write_csv(folder / "dic_001.csv", result)
    write_npz(folder / "dic_001.npz", result)
    return folder / "dic_001"


def test_files_have_the_dic_format_and_show_side_by_side(tmp_path):
    dic = _dic_files(tmp_path)
    initial = _cloud()
    displacement = initial @ np.array([[5e-4, 0.0], [0.0, -1.5e-4]]).T
    surface = surface_strain_map(initial, displacement, 0.002)
    names = write_strain_map(tmp_path / "strain_map_00000001", surface)
    assert names == ["strain_map_00000001.csv", "strain_map_00000001.npz"]
    measured, simulated = load_map(dic.with_suffix(".npz")), load_map(
        tmp_path / "strain_map_00000001.npz")
    assert sorted(simulated) == sorted(measured)
    for key in measured:
        assert simulated[key].dtype == measured[key].dtype, key
        assert simulated[key].ndim == measured[key].ndim, key
    header = (tmp_path / "strain_map_00000001.csv").read_text().splitlines()[0]
    assert header == dic.with_suffix(".csv").read_text().splitlines()[0]
    table = np.loadtxt(tmp_path / "strain_map_00000001.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(table[:, 4], 5e-4, rtol=1e-6)
    figure = plot_side_by_side(tmp_path / "strain_map_00000001.npz", dic.with_suffix(".npz"),
                               tmp_path / "side_by_side.png", "u")
    assert figure.stat().st_size > 10_000


RUN = {
    "specimen": {"dimension": 2, "size": [0.02, 0.02], "cell": 0.001, "seed": 2},
    "material": {"k_l": 1.0, "p": 0.6, "eps_min": 0.0002},
    "loading": {"test": "tension", "step": 4e-9, "max_strain": 2e-4, "fracture": False},
    "output": {"every": 100, "vtk_every": 0, "strain_map_every": 400},
}


def test_a_run_writes_strain_maps_the_dic_reader_loads(tmp_path):
    from mesolab.lattice.runner import LatticeRun, prepare_output
    from mesolab.lattice.scenario import parse_scenario

    scenario = parse_scenario(RUN)
    prepare_output(tmp_path, resume=False)
    summary = LatticeRun(scenario, tmp_path, quiet=True).run()
    steps = summary["steps"]
    written = sorted(p.name for p in tmp_path.glob("strain_map_*.npz"))
    expected = sorted({f"strain_map_{s:08d}.npz" for s in range(400, steps + 1, 400)}
                      | {f"strain_map_{steps:08d}.npz"})
    assert written == expected
    records = json.loads((tmp_path / "strain_maps.json").read_text())["images"]
    assert [r["step"] for r in records] == sorted(int(n[11:19]) for n in written)
    last = load_map(tmp_path / f"strain_map_{steps:08d}.npz")
    curve = np.loadtxt(tmp_path / "curve.csv", delimiter=",", skiprows=1)
    # elastic tension with smooth edges: the surface map's mean vertical strain is the
    # strain of the specimen, and it contracts laterally
    eyy = np.nanmean(last["eyy"])
    assert eyy == pytest.approx(curve[-1, 1], rel=0.05)
    assert np.nanmean(last["exx"]) == pytest.approx(curve[-1, 3], rel=0.25, abs=2e-6)
    assert np.nanmean(last["exx"]) < 0


def test_bad_strain_map_settings_fail_before_the_run(tmp_path):
    """A subset larger than the specimen fails when the run is set up, on the
    undeformed specimen, before any result is written."""
    from mesolab.lattice.runner import LatticeRun
    from mesolab.lattice.scenario import parse_scenario

    bad = {**RUN, "output": {**RUN["output"], "strain_map_subset": 0.5}}
    with pytest.raises(InputError):
        LatticeRun(parse_scenario(bad), tmp_path, quiet=True)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.validation
def test_dic_of_a_simulated_cracked_specimen_matches_its_surface_map(tmp_path):
    """Fig. 5.31: the lattice's own map beside the DIC of a speckle image that the
    lattice's node displacements deform; the DIC must see the same crack band."""
    from mesolab.analysis.surface_strain import speckle_images
    from mesolab.dic import Settings, analyse_pair
    from mesolab.dic.output import write_npz
    from mesolab.lattice.runner import LatticeRun, prepare_output
    from mesolab.lattice.scenario import parse_scenario

    data = {"specimen": {"dimension": 2, "size": [0.04, 0.04], "cell": 0.001, "seed": 1,
                         "notches": [{"x": 0.0, "y": 0.02, "width": 0.001, "depth": 0.004}]},
            "material": {"k_l": 1.0, "p": 0.6, "eps_min": 0.0002},
            "loading": {"test": "tension", "max_strain": 0.001,
                        "stop_at_fraction_of_peak": 0.4},
            "output": {"every": 100, "vtk_every": 0}}
    prepare_output(tmp_path, resume=False)
    run = LatticeRun(parse_scenario(data), tmp_path, quiet=True)
    run.run()
    initial, displacement = run.initial_position, run.state.position - run.initial_position
    simulated = surface_strain_map(initial, displacement, 0.001, subset=0.0031,
                                   pixel_size=1e-4)
    write_strain_map(tmp_path / "strain_map", simulated)
    reference, deformed = speckle_images(simulated, initial, displacement, seed=2)
    measured = analyse_pair(reference, deformed, Settings(subset=31, step=10))
    write_npz(tmp_path / "dic_001.npz", measured)
    plot_side_by_side(tmp_path / "strain_map.npz", tmp_path / "dic_001.npz",
                      tmp_path / "fig_5_31_eyy.png", "eyy", pixel_sizes=(1e-4, 1e-4))
    a, b = simulated.result.strain.eyy, measured.strain.eyy
    both = np.isfinite(a) & np.isfinite(b)
    assert both.mean() > 0.95
    # the crack band (eyy several times the elastic strain) is where both see it
    assert np.corrcoef(a[both], b[both])[0, 1] > 0.99
    assert np.sqrt(np.mean((a[both] - b[both]) ** 2)) < 0.1 * np.nanmax(a)
    band = np.nanargmax(np.nanmean(a, axis=1)), np.nanargmax(np.nanmean(b, axis=1))
    assert band[0] == band[1]
