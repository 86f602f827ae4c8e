"""Test setups of Chapter 5: which nodes are held, how they move, what is measured.

(Named ``setups`` rather than ``tests`` so that it is not mistaken for a test module.)

Every setup is built in the specimen's own frame, before any rotation of the specimen
(``specimen.rotation``); :func:`rotate_setup` turns the loading frame with it, so the
same test on a rotated specimen is the same physical test.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mesolab.errors import InputError
from mesolab.lattice.model import ALONG_AXIS, FULL_VECTOR, ROTATION, Boundary

AXES = {"x": 0, "y": 1, "z": 2}


@dataclass
class Setup:
    """A test: its boundary groups and the node sets and section used to measure it.

    Attributes
    ----------
    kind : str
        ``tension``, ``compression``, ``shear`` or ``torsion``.
    boundary : Boundary
        Constrained node groups; group 0 is the held face, group 1 the moving face.
    load_direction : (dim,) unit vector
        Direction in which the moving face is displaced (for shear: the shear direction).
    face_normal : (dim,) unit vector
        Normal of the loaded faces (along the specimen's loaded axis).
    gauge_length : float
        Initial distance between the loaded faces, m.
    held, moving : int arrays
        Nodes of the two loaded faces.
    lateral : list of (low nodes, high nodes, unit normal, width m)
        Pairs of opposite free faces, for the lateral strain (Poisson's ratio).
    section_point : (dim,)
        A point of the mid-section whose normal is ``face_normal``, m.
    increment : float
        Displacement of the moving face per step, m (rotation per step, rad, for torsion).
    """

    kind: str
    boundary: Boundary
    load_direction: np.ndarray
    face_normal: np.ndarray
    gauge_length: float
    held: np.ndarray
    moving: np.ndarray
    lateral: list = field(default_factory=list)
    section_point: np.ndarray | None = None
    increment: float = 0.0
    #: named reaction groups for force output: name -> (nodes, unit direction of the
    #: force the machine applies), see mesolab.analysis.forces
    force_groups: dict = field(default_factory=dict)
    #: the section (point, unit normal, area m^2) that fixes the beam-force scale
    force_section: tuple | None = None
    #: boundary group index per role ("load", "shear", "tension", ...)
    groups: dict = field(default_factory=dict)
    #: opening gauges: name -> (nodes on one side, nodes on the other, unit direction);
    #: the gauge reads the mean displacement of the second group minus that of the
    #: first along the direction, m (bending: "cmod", the crack-mouth opening)
    gauges: dict = field(default_factory=dict)


def face_nodes(position: np.ndarray, axis: int, value: float, tolerance: float) -> np.ndarray:
    """Indices of nodes whose coordinate ``axis`` is within ``tolerance`` of ``value``."""
    return np.flatnonzero(np.abs(position[:, axis] - value) <= tolerance)


def build_setup(kind: str, position: np.ndarray, size, axis: str, edges: str,
                increment: float, cell: float, loading=None) -> Setup:
    """Boundary conditions and measurement sets of a test on a box specimen.

    Parameters
    ----------
    kind : {"tension", "compression", "shear", "torsion"}
    position : ndarray, shape (N, dim)
        Node positions in the specimen frame (box ``[0, size]``), m.
    size : sequence of float
        Box extent, m.
    axis : {"x", "y", "z"}
        Loaded axis: normal of the loaded faces (for torsion: the bar axis).
    edges : {"smooth", "rough"}
        Smooth: only the loaded direction is imposed on the loaded faces; rough: all.
    increment : float
        Displacement per step of the moving face, m (torsion: rotation per step, rad).
    cell : float
        Grid side g, m (tolerance for finding face nodes).
    """
    if kind in ("three_point_bending", "nooru_mohamed"):
        from mesolab.loading.tests import bending_setup, nooru_mohamed_setup

        if loading is None:
            raise InputError(f"loading.test {kind!r} needs the [loading] table")
        builder = bending_setup if kind == "three_point_bending" else nooru_mohamed_setup
        return builder(position, size, increment, cell, loading)
    dimension = position.shape[1]
    size = np.asarray(size, float)
    if axis not in AXES or AXES[axis] >= dimension:
        raise InputError(f"loading.axis must be one of {list(AXES)[:dimension]} "
                         f"(got {axis!r})")
    if edges not in ("smooth", "rough"):
        raise InputError(f"loading.edges must be 'smooth' or 'rough' (got {edges!r})")
    a = AXES[axis]
    tolerance = 1e-6 * cell
    held = face_nodes(position, a, 0.0, tolerance)
    moving = face_nodes(position, a, size[a], tolerance)
    if len(held) == 0 or len(moving) == 0:
        raise InputError(f"no nodes on the loaded faces normal to {axis}")
    normal = np.eye(dimension)[a]
    boundary = Boundary.empty(len(position), dimension)
    others = [k for k in range(dimension) if k != a]
    if kind in ("tension", "compression"):
        sign = 1.0 if kind == "tension" else -1.0
        direction = normal.copy()
        mode = ALONG_AXIS if edges == "smooth" else FULL_VECTOR
        boundary.add_group(held, mode, vector=np.zeros(dimension), axis=normal)
        boundary.add_group(moving, mode, vector=sign * increment * normal, axis=normal)
    elif kind == "shear":
        direction = np.eye(dimension)[others[0]]
        mode = ALONG_AXIS if edges == "smooth" else FULL_VECTOR
        boundary.add_group(held, FULL_VECTOR, vector=np.zeros(dimension))
        boundary.add_group(moving, mode, vector=increment * direction, axis=direction)
    elif kind == "torsion":
        if dimension != 3:
            raise InputError("loading.test 'torsion' needs a 3D specimen (got dimension 2)")
        direction = normal.copy()
        centre = 0.5 * size
        boundary.add_group(held, FULL_VECTOR, vector=np.zeros(dimension))
        boundary.add_group(moving, ROTATION, axis=normal, centre=centre, angle=increment)
    else:
        raise InputError("loading.test must be 'tension', 'compression', 'shear' or "
                         f"'torsion' (got {kind!r})")
    lateral = []
    for k in others:
        low = face_nodes(position, k, 0.0, tolerance)
        high = face_nodes(position, k, size[k], tolerance)
        # nodes shared with the loaded faces are held; keep the free ones
        low = np.setdiff1d(low, np.concatenate((held, moving)))
        high = np.setdiff1d(high, np.concatenate((held, moving)))
        if len(low) and len(high):
            lateral.append((low, high, np.eye(dimension)[k], float(size[k])))
    section = 0.5 * size
    return Setup(kind=kind, boundary=boundary, load_direction=direction,
                 face_normal=normal, gauge_length=float(size[a]), held=held, moving=moving,
                 lateral=lateral, section_point=section, increment=increment)


def rotation_matrix(dimension: int, axis, angle_deg: float) -> np.ndarray:
    """Rotation matrix for ``specimen.rotation`` (2D: in-plane, the axis is ignored)."""
    angle = np.radians(angle_deg)
    if dimension == 2:
        c, s = np.cos(angle), np.sin(angle)
        return np.array([[c, -s], [s, c]])
    from scipy.spatial.transform import Rotation

    axis = np.asarray(axis, float)
    norm = np.linalg.norm(axis)
    if norm == 0:
        raise InputError(f"specimen.rotation.axis must be a non-zero vector (got {list(axis)})")
    return Rotation.from_rotvec(axis / norm * angle).as_matrix()


def rotate_setup(setup: Setup, matrix: np.ndarray) -> Setup:
    """Rotate a setup's loading frame by ``matrix`` (positions are rotated separately,
    about the origin, with the same matrix)."""
    b = setup.boundary
    b.vector = b.vector @ matrix.T
    b.axis = b.axis @ matrix.T
    b.centre = b.centre @ matrix.T
    setup.load_direction = matrix @ setup.load_direction
    setup.face_normal = matrix @ setup.face_normal
    setup.section_point = matrix @ setup.section_point
    setup.lateral = [(lo, hi, matrix @ n, w) for lo, hi, n, w in setup.lateral]
    setup.force_groups = {k: (nodes, matrix @ d) for k, (nodes, d) in
                          setup.force_groups.items()}
    setup.gauges = {k: (a, b, matrix @ d) for k, (a, b, d) in setup.gauges.items()}
    if setup.force_section is not None:
        point, normal, area = setup.force_section
        setup.force_section = (matrix @ point, matrix @ normal, area)
    return setup
