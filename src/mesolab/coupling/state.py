"""The state of a coupled DEM-FEM model and the adapter that runs part engines on it.

:class:`CoupledState` holds a :class:`~mesolab.dem.SphereState` (``spheres``), an
:class:`~mesolab.fem.ElasticState` (``solid``) and the sphere-surface contact list; its
:meth:`~CoupledState.arrays` prefix each part's arrays (``spheres.position``,
``solid.displacement``, ``surface.pair``) so :class:`mesolab.core.Simulation`
checkpoints a coupled run unchanged. :class:`On` applies an existing DEM or FEM engine to
its part, so one simulation runs the DEM engines, the FEM engines and the coupling
(:class:`mesolab.coupling.SurfaceContact`) in one ordered list with one time step: the
"further step" of thesis App. B.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from mesolab.core import Engine, State
from mesolab.dem.state import SphereState
from mesolab.errors import InputError
from mesolab.fem.state import ElasticState

#: the two parts of a coupled state that :class:`On` can name
PARTS = ("spheres", "solid")


def _empty(*shape, dtype=np.float64):
    return np.zeros(shape, dtype)


def boundary_faces(tetrahedra: np.ndarray, position: np.ndarray) -> np.ndarray:
    """The solid's boundary triangles, oriented outwards, shape (k, 3) int32.

    A boundary face belongs to exactly one tetrahedron; its corners are ordered so that
    ``(b - a) x (c - a)`` points away from the tetrahedron's fourth corner. Faces are
    sorted by their sorted node triple (a fixed order, independent of the thread count).
    """
    tetrahedra = np.asarray(tetrahedra, np.int64)
    position = np.asarray(position, np.float64)
    local = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]])
    faces = tetrahedra[:, local].reshape(-1, 3)
    opposite = tetrahedra[:, [0, 1, 2, 3]].reshape(-1)
    key = np.sort(faces, axis=1)
    order = np.lexsort((key[:, 2], key[:, 1], key[:, 0]))
    key, faces, opposite = key[order], faces[order], opposite[order]
    same_next = np.all(key[1:] == key[:-1], axis=1)
    once = np.ones(len(key), bool)
    once[1:] &= ~same_next
    once[:-1] &= ~same_next
    faces, opposite = faces[once], opposite[once]
    a, b, c = (position[faces[:, k]] for k in range(3))
    normal = np.cross(b - a, c - a)
    inward = np.einsum("ij,ij->i", normal, position[opposite] - a) > 0
    faces[inward] = faces[inward][:, [0, 2, 1]]
    return np.ascontiguousarray(faces, dtype=np.int32)


@dataclasses.dataclass
class SurfaceContacts(State):
    """The sphere-surface contact list (m pairs of k boundary faces; SI units).

    Attributes
    ----------
    face : (k, 3) int32
        Boundary triangles of the solid, outward (:func:`boundary_faces`).
    pair : (m, 2) int32
        Candidate ``(sphere, face)`` pairs, sorted, from the last broad-phase build.
    shear : (m, 3) float64
        Tangential displacement history [m] (Eq. 2.2's Delta u_s).
    weight : (m, 3) float64
        Barycentric weights of the closest point on the pair's triangle.
    point : (m, 3) float64
        Closest point (the contact point) [m].
    distance : (m,) float64
        Centre-to-point distance [m].
    feature : (m,) int32
        Voronoi feature of the closest point (0 face, 1-3 vertices, 4-6 edges).
    in_front, active : (m,) bool
        The centre is outside the face's plane; the pair is a counted contact.
    contact_force, contact_moment : (m, 3) float64
        Force on the sphere [N]; ``n x F_s`` [N].
    overlap : (m,) float64
        ``r - distance`` of active pairs [m], else 0.
    sphere_offset : (n + 1,) int64
        Sphere -> pairs CSR offsets (the pairs are sorted by sphere).
    node_offset : (N + 1,) int64, node_entry : (3 m,) int32
        Node -> entries ``3 p + k`` CSR of the solid's N nodes.
    reference_sphere, reference_node : (n, 3), (N, 3) float64
        Sphere centres and node positions at the last build [m] (NaN: never built).
    """

    face: np.ndarray
    reference_sphere: np.ndarray
    reference_node: np.ndarray
    node_offset: np.ndarray
    sphere_offset: np.ndarray
    pair: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0, 2, dtype=np.int32))
    shear: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0, 3))
    weight: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0, 3))
    point: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0, 3))
    distance: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0))
    feature: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0, dtype=np.int32))
    in_front: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0, dtype=bool))
    active: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0, dtype=bool))
    contact_force: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0, 3))
    contact_moment: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0, 3))
    overlap: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0))
    node_entry: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0, dtype=np.int32))


@dataclasses.dataclass
class CoupledState(State):
    """Spheres, an elastic solid and their contacts, checkpointed part by part.

    Attributes
    ----------
    spheres : SphereState
        The DEM part (its own sphere-sphere and sphere-wall contacts included).
    solid : ElasticState
        The FEM part.
    surface : SurfaceContacts
        Sphere-surface contacts between the two.
    """

    spheres: SphereState
    solid: ElasticState
    surface: SurfaceContacts

    @classmethod
    def build(cls, spheres: SphereState, solid: ElasticState) -> CoupledState:
        """Couple ``spheres`` with ``solid`` (no contact listed yet)."""
        if not isinstance(spheres, SphereState):
            raise InputError(f"spheres must be a SphereState (got {type(spheres).__name__})")
        if not isinstance(solid, ElasticState):
            raise InputError(f"solid must be an ElasticState (got {type(solid).__name__})")
        surface = SurfaceContacts(
            face=boundary_faces(solid.tetrahedra, solid.initial_position),
            reference_sphere=np.full((spheres.count, 3), np.nan),
            reference_node=np.full((solid.nodes, 3), np.nan),
            node_offset=np.zeros(solid.nodes + 1, np.int64),
            sphere_offset=np.zeros(spheres.count + 1, np.int64))
        return cls(spheres=spheres, solid=solid, surface=surface)

    def arrays(self) -> dict[str, np.ndarray]:
        """Every part's arrays, prefixed ``spheres.``, ``solid.``, ``surface.``."""
        return {f"{field.name}.{name}": value
                for field in dataclasses.fields(self)
                for name, value in getattr(self, field.name).arrays().items()}

    def restore(self, arrays: dict[str, np.ndarray]) -> None:
        """Restore every part from :meth:`arrays`."""
        for field in dataclasses.fields(self):
            prefix = f"{field.name}."
            getattr(self, field.name).restore({name[len(prefix):]: value
                                               for name, value in arrays.items()
                                               if name.startswith(prefix)})

    def momentum(self) -> np.ndarray:
        """Total linear momentum of spheres and nodes [kg m/s], shape (3,) (mid-step
        velocities: conserved exactly by the leapfrog when the forces sum to zero)."""
        spheres = np.einsum("n,ni->i", self.spheres.mass, self.spheres.velocity)
        nodes = np.einsum("n,ni->i", self.solid.mass, self.solid.velocity)
        return spheres + nodes


class On(Engine):
    """Apply a DEM or FEM ``engine`` to one part (``"spheres"`` or ``"solid"``) of a
    :class:`CoupledState`; its time-step limit and its own data are delegated."""

    def __init__(self, part: str, engine: Engine):
        if part not in PARTS:
            raise InputError(f"On: part must be one of {', '.join(PARTS)} (got {part!r})")
        if not isinstance(engine, Engine):
            raise InputError(f"On: engine must be an Engine (got {type(engine).__name__})")
        self.part = part
        self.engine = engine

    def apply(self, state: CoupledState, simulation) -> None:
        self.engine.apply(getattr(state, self.part), simulation)

    def critical_time_step(self, state: CoupledState) -> float:
        return self.engine.critical_time_step(getattr(state, self.part))

    def arrays(self) -> dict[str, np.ndarray]:
        return self.engine.arrays()

    def restore(self, arrays: dict[str, np.ndarray]) -> None:
        self.engine.restore(arrays)

    def __repr__(self) -> str:
        return f"On({self.part!r}, {type(self.engine).__name__})"
