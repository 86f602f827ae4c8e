"""Tetrahedral meshes of the FEM package (thesis App. B.2, Fig. B.5).

:class:`TetraMesh` holds node positions and 4-node connectivity with positive volumes;
:func:`box_mesh` splits the cells of a structured grid of a beam ``L x B x H`` into 5 or
6 tetrahedra (both conforming); :func:`read_mesh` reads any tetrahedral mesh meshio
knows (Gmsh, VTK, Abaqus, ...).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mesolab.errors import InputError

#: an element whose volume is below this fraction of its longest edge cubed is degenerate
DEGENERATE = 1e-10

# corner c = a + 2 b + 4 c' of a unit cell at offset (a, b, c')
_CORNERS = np.array([[a, b, c] for c in (0, 1) for b in (0, 1) for a in (0, 1)])

# Kuhn (Freudenthal) split: every monotone edge path from corner 0 to corner 7, one per
# permutation of the axes; translation-invariant, hence conforming for any grid
_SIX = np.array([[0, 1, 3, 7], [0, 1, 5, 7], [0, 2, 3, 7],
                 [0, 2, 6, 7], [0, 4, 5, 7], [0, 4, 6, 7]])
# five-tetrahedron split: a central tetrahedron on the corners of one parity and four
# corner tetrahedra; the face diagonals match between neighbours only when the parity
# alternates from cell to cell (a checkerboard of the two variants)
_FIVE_EVEN = np.array([[0, 3, 5, 6], [1, 0, 3, 5], [2, 0, 3, 6], [4, 0, 5, 6],
                       [7, 3, 5, 6]])
_FIVE_ODD = np.array([[1, 2, 4, 7], [0, 1, 2, 4], [3, 1, 2, 7], [5, 1, 4, 7],
                      [6, 2, 4, 7]])


def signed_volumes(nodes: np.ndarray, tetrahedra: np.ndarray) -> np.ndarray:
    """Signed volumes of tetrahedra [m^3], shape (m,): positive for a right-handed
    corner order (corners 1, 2, 3 seen counter-clockwise from outside corner 0's face)."""
    x = nodes[tetrahedra]
    edges = x[:, 1:, :] - x[:, :1, :]
    return np.einsum("ij,ij->i", edges[:, 0], np.cross(edges[:, 1], edges[:, 2])) / 6.0


class TetraMesh:
    """Nodes and linear 4-node tetrahedra with positive volumes.

    Parameters
    ----------
    nodes : array_like, shape (n, 3)
        Node positions [m].
    tetrahedra : array_like of int, shape (m, 4)
        Corner nodes of each element.
    fix_orientation : bool
        Swap two corners of elements with negative volume instead of refusing them.

    Raises
    ------
    InputError
        Bad shapes, non-finite positions, node indices out of range, repeated corners,
        nodes that belong to no element, inverted elements (unless ``fix_orientation``)
        and degenerate (flat) elements, each named by index.
    """

    def __init__(self, nodes, tetrahedra, fix_orientation: bool = False):
        nodes = np.array(nodes, dtype=np.float64)
        tetrahedra = np.array(tetrahedra)
        if nodes.ndim != 2 or nodes.shape[1] != 3 or len(nodes) < 4:
            raise InputError(f"mesh nodes must have shape (n >= 4, 3) (got {nodes.shape})")
        if not np.all(np.isfinite(nodes)):
            raise InputError(f"mesh node {int(np.argwhere(~np.isfinite(nodes))[0, 0])} has a "
                             "non-finite position")
        if tetrahedra.ndim != 2 or tetrahedra.shape[1] != 4 or len(tetrahedra) < 1:
            raise InputError("mesh tetrahedra must have shape (m >= 1, 4) "
                             f"(got {tetrahedra.shape})")
        if tetrahedra.dtype.kind not in "iu":
            raise InputError(f"mesh tetrahedra must be integers (got {tetrahedra.dtype})")
        bad = np.flatnonzero((tetrahedra < 0).any(axis=1) | (tetrahedra >= len(nodes)).any(axis=1))
        if bad.size:
            raise InputError(f"tetrahedron {bad[0]} has node indices {tetrahedra[bad[0]].tolist()} "
                             f"outside 0..{len(nodes) - 1}")
        tetrahedra = tetrahedra.astype(np.int32)
        ordered = np.sort(tetrahedra, axis=1)
        bad = np.flatnonzero((ordered[:, 1:] == ordered[:, :-1]).any(axis=1))
        if bad.size:
            raise InputError(f"tetrahedron {bad[0]} repeats a node ({tetrahedra[bad[0]].tolist()})")
        used = np.zeros(len(nodes), bool)
        used[tetrahedra.ravel()] = True
        if not used.all():
            raise InputError(f"mesh node {int(np.argmin(used))} belongs to no tetrahedron")
        volume = signed_volumes(nodes, tetrahedra)
        x = nodes[tetrahedra]
        pairs = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
        longest = np.max([np.linalg.norm(x[:, i] - x[:, j], axis=1) for i, j in pairs], axis=0)
        bad = np.flatnonzero(np.abs(volume) <= DEGENERATE * longest**3)
        if bad.size:
            raise InputError(f"tetrahedron {bad[0]} is degenerate (volume {volume[bad[0]]:.3g} m^3 "
                             f"for edges up to {longest[bad[0]]:.3g} m)")
        inverted = volume < 0
        if inverted.any():
            if not fix_orientation:
                first = int(np.argmax(inverted))
                raise InputError(f"tetrahedron {first} is inverted (volume {volume[first]:.3g} m^3 "
                                 "< 0); reorder its corners or use fix_orientation=True")
            tetrahedra[inverted] = tetrahedra[inverted][:, [0, 2, 1, 3]]
        self.nodes = nodes
        self.tetrahedra = tetrahedra

    @property
    def volumes(self) -> np.ndarray:
        """Element volumes [m^3], shape (m,), all > 0."""
        return signed_volumes(self.nodes, self.tetrahedra)

    def boundary_faces(self) -> np.ndarray:
        """Triangles that belong to one element only, shape (k, 3) (sorted node triples)."""
        faces = np.sort(self.tetrahedra[:, [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]]]
                        .reshape(-1, 3), axis=1)
        unique, count = np.unique(faces, axis=0, return_counts=True)
        if (count > 2).any():
            raise InputError(f"mesh is not conforming: face {unique[count > 2][0].tolist()} "
                             f"is shared by {count.max()} tetrahedra")
        return unique[count == 1]

    def face_area_shares(self, axis: int, value: float, tolerance: float) -> np.ndarray:
        """Each node's share of the boundary faces in the plane ``x[axis] = value`` [m^2],
        shape (n,): a third of each triangle's area at each of its corners, the
        consistent nodal load of a uniform traction on linear triangles (per unit
        traction). Zero off the plane; nodes within ``tolerance`` [m] count as on it."""
        faces = self.boundary_faces()
        on_plane = np.abs(self.nodes[:, axis] - value) <= tolerance
        faces = faces[on_plane[faces].all(axis=1)]
        x = self.nodes[faces]
        area = 0.5 * np.linalg.norm(np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]), axis=1)
        share = np.zeros(len(self.nodes))
        np.add.at(share, faces.ravel(), np.repeat(area / 3.0, 3))   # setup only, not per step
        return share

    def __repr__(self) -> str:
        return f"TetraMesh({len(self.nodes)} nodes, {len(self.tetrahedra)} tetrahedra)"


def box_mesh(length: float, width: float, height: float, divisions, scheme: str = "six",
             distortion: float = 0.0, seed: int | None = None) -> TetraMesh:
    """A structured tetrahedral mesh of the beam ``[0, L] x [0, B] x [0, H]``.

    Parameters
    ----------
    length, width, height : float
        Beam size along x, y, z [m].
    divisions : sequence of 3 int
        Cells along x, y, z (each >= 1).
    scheme : {"six", "five"}
        Tetrahedra per hexahedral cell: 6 (Kuhn split along one diagonal) or 5 (one
        central tetrahedron, alternating between neighbouring cells). Both conform.
    distortion : float
        Interior nodes are moved by up to this fraction of the cell size along each axis
        (uniform random, for patch tests on distorted meshes); boundary nodes stay on
        the faces. 0 <= distortion < 0.3.
    seed : int, optional
        Seed of the ``numpy.random.Generator`` of the distortion (needed if it is > 0).

    Returns
    -------
    TetraMesh
        Node ``i + (nx + 1) (j + (ny + 1) k)`` sits at grid point ``(i, j, k)``.
    """
    for name, value in (("length", length), ("width", width), ("height", height)):
        if not (np.isfinite(value) and value > 0):
            raise InputError(f"mesh.{name} must be > 0 m (got {value!r})")
    divisions = np.asarray(divisions)
    if (divisions.shape != (3,) or divisions.dtype.kind not in "iu" or (divisions < 1).any()
            or (divisions > 2000).any()):
        raise InputError(f"mesh.divisions must be 3 integers in 1..2000 (got {divisions.tolist()})")
    if scheme not in ("five", "six"):
        raise InputError(f"mesh.scheme must be 'five' or 'six' (got {scheme!r})")
    if not 0.0 <= distortion < 0.3:
        raise InputError(f"mesh.distortion must be in [0, 0.3) (got {distortion!r})")
    nx, ny, nz = (int(d) for d in divisions)
    axes = [np.linspace(0.0, size, count + 1)
            for size, count in ((length, nx), (width, ny), (height, nz))]
    k, j, i = np.meshgrid(np.arange(nz + 1), np.arange(ny + 1), np.arange(nx + 1), indexing="ij")
    nodes = np.stack([axes[0][i.ravel()], axes[1][j.ravel()], axes[2][k.ravel()]], axis=1)
    if distortion > 0.0:
        if seed is None:
            raise InputError("mesh.seed is required when mesh.distortion > 0")
        rng = np.random.default_rng(seed)
        cell = np.array([length / nx, width / ny, height / nz])
        shift = rng.uniform(-distortion, distortion, nodes.shape) * cell
        grid = np.stack([i.ravel(), j.ravel(), k.ravel()], axis=1)
        on_face = (grid == 0) | (grid == np.array([nx, ny, nz]))
        shift[on_face] = 0.0      # each node stays on every face it lies on
        nodes = nodes + shift
    ci, cj, ck = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    ci, cj, ck = ci.ravel(), cj.ravel(), ck.ravel()
    corner = ((ci[:, None] + _CORNERS[:, 0])
              + (nx + 1) * ((cj[:, None] + _CORNERS[:, 1]) + (ny + 1) * (ck[:, None] + _CORNERS[:, 2])))
    if scheme == "six":
        tetrahedra = corner[:, _SIX].reshape(-1, 4)
    else:
        odd = ((ci + cj + ck) % 2 == 1)[:, None, None]
        tetrahedra = np.where(odd, corner[:, _FIVE_ODD], corner[:, _FIVE_EVEN]).reshape(-1, 4)
    return TetraMesh(nodes, tetrahedra, fix_orientation=True)


def read_mesh(path: str | Path) -> TetraMesh:
    """Read the linear tetrahedra of any mesh file meshio reads (``.msh``, ``.vtu``, ...).

    Other cell types (boundary triangles, lines) are ignored, nodes that belong to no
    tetrahedron are dropped, and inverted elements are reoriented.
    """
    import meshio

    path = Path(path)
    if not path.is_file():
        raise InputError(f"mesh.file {str(path)!r} does not exist or is not a file")
    try:
        data = meshio.read(path)
    except Exception as error:       # meshio raises many kinds for unreadable files
        raise InputError(f"mesh.file {str(path)!r} cannot be read by meshio ({error})") from None
    blocks = [block.data for block in data.cells if block.type == "tetra"]
    if not blocks:
        kinds = sorted({block.type for block in data.cells})
        raise InputError(f"mesh.file {str(path)!r} holds no linear tetrahedra (cell types: "
                         f"{', '.join(kinds) or 'none'})")
    tetrahedra = np.concatenate(blocks).astype(np.int64)
    used = np.unique(tetrahedra)
    points = np.asarray(data.points, dtype=np.float64)
    if points.shape[1] != 3:
        raise InputError(f"mesh.file {str(path)!r} has {points.shape[1]}-D points (need 3-D)")
    renumber = np.full(len(points), -1, np.int64)
    renumber[used] = np.arange(len(used))
    return TetraMesh(points[used], renumber[tetrahedra], fix_orientation=True)
