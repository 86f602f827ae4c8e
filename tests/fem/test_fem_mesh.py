"""Meshes: conforming box splits, orientation, clear errors, reading with meshio."""

from __future__ import annotations

import meshio
import numpy as np
import pytest

from mesolab.errors import InputError
from mesolab.fem import TetraMesh, box_mesh, read_mesh

UNIT = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])


@pytest.mark.parametrize("scheme, per_cell", [("six", 6), ("five", 5)])
@pytest.mark.parametrize("distortion", [0.0, 0.2])
def test_box_mesh_fills_the_beam_and_conforms(scheme, per_cell, distortion):
    nx, ny, nz = 4, 3, 2
    mesh = box_mesh(0.4, 0.3, 0.2, (nx, ny, nz), scheme=scheme, distortion=distortion, seed=4)
    assert mesh.tetrahedra.dtype == np.int32 and mesh.nodes.dtype == np.float64
    assert len(mesh.tetrahedra) == per_cell * nx * ny * nz
    assert len(mesh.nodes) == (nx + 1) * (ny + 1) * (nz + 1)
    assert (mesh.volumes > 0).all()
    assert mesh.volumes.sum() == pytest.approx(0.4 * 0.3 * 0.2, rel=1e-12)
    # conforming: every interior face is shared by exactly two tetrahedra, and the
    # boundary is the beam's surface, each cell face split in two triangles
    faces = mesh.boundary_faces()
    assert len(faces) == 2 * 2 * (nx * ny + ny * nz + nx * nz)
    centroid = mesh.nodes[faces].mean(axis=1)
    on_surface = ((np.abs(centroid) < 1e-12) | (np.abs(centroid - [0.4, 0.3, 0.2]) < 1e-12))
    assert on_surface.any(axis=1).all()


def test_distortion_is_seeded_and_keeps_faces_flat():
    a = box_mesh(1, 1, 1, (3, 3, 3), distortion=0.2, seed=1)
    b = box_mesh(1, 1, 1, (3, 3, 3), distortion=0.2, seed=1)
    c = box_mesh(1, 1, 1, (3, 3, 3), distortion=0.2, seed=2)
    np.testing.assert_array_equal(a.nodes, b.nodes)
    assert not np.array_equal(a.nodes, c.nodes)
    regular = box_mesh(1, 1, 1, (3, 3, 3))
    for axis in range(3):
        for value in (0.0, 1.0):
            on_face = regular.nodes[:, axis] == value
            np.testing.assert_array_equal(a.nodes[on_face, axis], value)


def test_inverted_element_is_named_or_fixed():
    nodes = np.vstack([UNIT, [[1, 1, 1.0]]])
    tetrahedra = np.array([[0, 1, 2, 3], [1, 3, 2, 4], [0, 2, 1, 3]])
    with pytest.raises(InputError, match="tetrahedron 1 is inverted"):
        TetraMesh(nodes, tetrahedra[:2])
    fixed = TetraMesh(nodes, tetrahedra, fix_orientation=True)
    assert (fixed.volumes > 0).all()
    np.testing.assert_allclose(fixed.volumes, [1 / 6, 2 / 6, 1 / 6])
    # the fixed elements keep their nodes
    np.testing.assert_array_equal(np.sort(fixed.tetrahedra, axis=1), np.sort(tetrahedra, axis=1))


@pytest.mark.parametrize("nodes, tetrahedra, message", [
    (np.vstack([UNIT, [[0.5, 0.5, 0]]]), [[0, 1, 2, 3], [0, 1, 2, 4]], "tetrahedron 1 is degenerate"),
    (UNIT, [[0, 1, 2, 7]], "tetrahedron 0 has node indices"),
    (UNIT, [[0, 1, 1, 3]], "tetrahedron 0 repeats a node"),
    (np.vstack([UNIT, [[5, 5, 5.0]]]), [[0, 1, 2, 3]], "mesh node 4 belongs to no tetrahedron"),
    (UNIT[:, :2], [[0, 1, 2, 3]], "shape"),
    (np.where(UNIT == 1, np.nan, UNIT), [[0, 1, 2, 3]], "non-finite"),
])
def test_bad_meshes_fail_with_a_named_element(nodes, tetrahedra, message):
    with pytest.raises(InputError, match=message):
        TetraMesh(nodes, tetrahedra)


@pytest.mark.parametrize("arguments, message", [
    ((0.0, 1, 1, (1, 1, 1)), "mesh.length must be > 0"),
    ((1, 1, 1, (1, 0, 1)), "mesh.divisions"),
    ((1, 1, 1, (1, 1)), "mesh.divisions"),
])
def test_box_mesh_rejects_bad_sizes(arguments, message):
    with pytest.raises(InputError, match=message):
        box_mesh(*arguments)


def test_read_mesh_round_trip_reorients_and_drops_unused_nodes(tmp_path):
    mesh = box_mesh(0.2, 0.1, 0.1, (2, 1, 1), scheme="five")
    tetrahedra = mesh.tetrahedra.copy()
    tetrahedra[0] = tetrahedra[0, [1, 0, 2, 3]]           # inverted in the file
    points = np.vstack([mesh.nodes, [[9.0, 9.0, 9.0]]])     # a geometry point, no element
    path = tmp_path / "beam.vtu"
    meshio.write(path, meshio.Mesh(points, [("triangle", np.array([[0, 1, 2]])),
                                            ("tetra", tetrahedra)]))
    read = read_mesh(path)
    np.testing.assert_allclose(read.nodes, mesh.nodes)
    assert (read.volumes > 0).all()
    np.testing.assert_allclose(read.volumes, mesh.volumes)


def test_read_mesh_without_tetrahedra_or_file_fails(tmp_path):
    path = tmp_path / "surface.vtu"
    meshio.write(path, meshio.Mesh(UNIT, [("triangle", np.array([[0, 1, 2]]))]))
    with pytest.raises(InputError, match="no linear tetrahedra"):
        read_mesh(path)
    with pytest.raises(InputError, match="does not exist"):
        read_mesh(tmp_path / "missing.msh")
