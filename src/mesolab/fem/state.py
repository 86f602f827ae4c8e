"""The state of an explicit linear-elastic FEM body (thesis App. B.2): arrays only.

Nodes carry position, displacement, velocity, force, reaction and lumped mass; elements
carry their corners, shape-function gradients and volumes; the node -> (element,
corner) CSR lets every node gather its element forces (see :mod:`._kernels`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from mesolab.core import State
from mesolab.errors import InputError
from mesolab.fem import _kernels
from mesolab.fem.mesh import TetraMesh


@dataclasses.dataclass
class ElasticState(State):
    """Nodes, elements and material of a linear-elastic tetrahedral body (SI units).

    Attributes
    ----------
    initial_position : (n, 3) float64
        Reference node positions [m].
    displacement, velocity, force, reaction : (n, 3) float64
        Nodal displacement [m], velocity [m/s] (at the half step, leapfrog), total force
        [N] of the current step, and the force the supports apply on constrained
        components [N] (zero elsewhere).
    mass : (n,) float64
        Lumped nodal mass [kg]: rho V / 4 of every element of the node.
    tetrahedra : (m, 4) int32
        Element corners (positive volume).
    gradient : (m, 4, 3) float64
        Gradients of the 4 linear shape functions [1/m].
    volume : (m,) float64
        Element volumes [m^3].
    node_start : (n + 1,) int64, node_slot : (4 m,) int32
        CSR of each node's slots ``4 e + a`` (element e, corner a), by element index.
    constrained : (n, 3) bool
        Components whose velocity is prescribed.
    prescribed_velocity : (n, 3) float64
        Their velocity [m/s] (ignored where not constrained).
    young_modulus, poisson_ratio, density : float
        E [Pa], nu [-], rho [kg/m^3].
    """

    initial_position: np.ndarray
    displacement: np.ndarray
    velocity: np.ndarray
    force: np.ndarray
    reaction: np.ndarray
    mass: np.ndarray
    tetrahedra: np.ndarray
    gradient: np.ndarray
    volume: np.ndarray
    node_start: np.ndarray
    node_slot: np.ndarray
    constrained: np.ndarray
    prescribed_velocity: np.ndarray
    young_modulus: float
    poisson_ratio: float
    density: float

    @property
    def nodes(self) -> int:
        return len(self.initial_position)

    @property
    def elements(self) -> int:
        return len(self.tetrahedra)

    @property
    def lame(self) -> tuple[float, float]:
        """Lame's constants (lambda, mu) [Pa] of E and nu."""
        return lame_constants(self.young_modulus, self.poisson_ratio)

    @property
    def dilatational_wave_speed(self) -> float:
        """c_d = sqrt(E (1 - nu) / (rho (1 + nu) (1 - 2 nu))) [m/s]."""
        e, nu, rho = self.young_modulus, self.poisson_ratio, self.density
        return math.sqrt(e * (1.0 - nu) / (rho * (1.0 + nu) * (1.0 - 2.0 * nu)))

    @property
    def position(self) -> np.ndarray:
        """Current node positions [m], shape (n, 3)."""
        return self.initial_position + self.displacement


def check_material(young_modulus: float, poisson_ratio: float, density: float,
                   prefix: str = "material") -> None:
    """InputError unless E > 0, -1 < nu < 0.5 and rho > 0 (all finite)."""
    if not (math.isfinite(young_modulus) and young_modulus > 0):
        raise InputError(f"{prefix}.young_modulus must be > 0 Pa (got {young_modulus!r})")
    if not (math.isfinite(poisson_ratio) and -1.0 < poisson_ratio < 0.5):
        raise InputError(f"{prefix}.poisson_ratio must be in (-1, 0.5) (got {poisson_ratio!r})")
    if not (math.isfinite(density) and density > 0):
        raise InputError(f"{prefix}.density must be > 0 kg/m^3 (got {density!r})")


def lame_constants(young_modulus: float, poisson_ratio: float) -> tuple[float, float]:
    """lambda = E nu / ((1 + nu)(1 - 2 nu)), mu = E / (2 (1 + nu)) [Pa]."""
    nu = poisson_ratio
    return (young_modulus * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
            young_modulus / (2.0 * (1.0 + nu)))


def node_slots(tetrahedra: np.ndarray, nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """The node -> slot CSR: ``node_slot[node_start[n]:node_start[n + 1]]`` are the slots
    ``4 e + a`` with ``tetrahedra[e, a] == n``, in increasing element order."""
    flat = np.asarray(tetrahedra).ravel()
    node_slot = np.argsort(flat, kind="stable").astype(np.int32)
    node_start = np.zeros(nodes + 1, np.int64)
    np.cumsum(np.bincount(flat, minlength=nodes), out=node_start[1:])
    return node_start, node_slot


def element_geometry(position: np.ndarray, tetrahedra: np.ndarray):
    """Shape-function gradients (m, 4, 3) [1/m] and volumes (m,) [m^3] (App. B.2)."""
    position = np.ascontiguousarray(position, dtype=np.float64)
    tetrahedra = np.ascontiguousarray(tetrahedra, dtype=np.int32)
    if position.ndim != 2 or position.shape[1] != 3:
        raise InputError(f"position must have shape (n, 3) (got {position.shape})")
    if tetrahedra.ndim != 2 or tetrahedra.shape[1] != 4:
        raise InputError(f"tetrahedra must have shape (m, 4) (got {tetrahedra.shape})")
    if tetrahedra.size and (tetrahedra.min() < 0 or tetrahedra.max() >= len(position)):
        raise InputError("tetrahedra refer to nodes outside position")
    gradient = np.empty((len(tetrahedra), 4, 3))
    volume = np.empty(len(tetrahedra))
    _kernels.element_geometry(position, tetrahedra, gradient, volume)
    return gradient, volume


def elastic_state(mesh: TetraMesh, young_modulus: float, poisson_ratio: float,
                  density: float) -> ElasticState:
    """A body at rest, unconstrained, on ``mesh`` of an isotropic elastic material.

    Parameters
    ----------
    mesh : TetraMesh
    young_modulus : float
        E [Pa].
    poisson_ratio : float
        nu, in (-1, 0.5).
    density : float
        rho [kg/m^3].
    """
    if not isinstance(mesh, TetraMesh):
        raise InputError(f"mesh must be a TetraMesh (got {type(mesh).__name__})")
    check_material(float(young_modulus), float(poisson_ratio), float(density))
    nodes = len(mesh.nodes)
    gradient, volume = element_geometry(mesh.nodes, mesh.tetrahedra)
    node_start, node_slot = node_slots(mesh.tetrahedra, nodes)
    mass = np.empty(nodes)
    _kernels.lumped_mass(volume, float(density), node_start, node_slot, mass)
    zeros = np.zeros((nodes, 3))
    return ElasticState(
        initial_position=mesh.nodes.copy(), displacement=zeros.copy(), velocity=zeros.copy(),
        force=zeros.copy(), reaction=zeros.copy(), mass=mass,
        tetrahedra=mesh.tetrahedra.copy(), gradient=gradient, volume=volume,
        node_start=node_start, node_slot=node_slot,
        constrained=np.zeros((nodes, 3), bool), prescribed_velocity=zeros.copy(),
        young_modulus=float(young_modulus), poisson_ratio=float(poisson_ratio),
        density=float(density))


def internal_force(state: ElasticState, element_force: np.ndarray | None = None) -> np.ndarray:
    """Internal nodal forces -K u [N], shape (n, 3), of the state's displacement.

    ``element_force`` (m, 4, 3) is optional scratch for the element pass.
    """
    if element_force is None:
        element_force = np.empty((state.elements, 4, 3))
    lame_lambda, lame_mu = state.lame
    _kernels.element_forces(state.displacement, state.tetrahedra, state.gradient, state.volume,
                            lame_lambda, lame_mu, element_force)
    force = np.empty((state.nodes, 3))
    _kernels.gather_nodes(element_force.reshape(-1, 3), state.node_start, state.node_slot, force)
    return force


def strain_stress(state: ElasticState) -> tuple[np.ndarray, np.ndarray]:
    """Element strain [-] and stress [Pa] tensors, each (m, 3, 3), constant per element."""
    strain = np.empty((state.elements, 3, 3))
    stress = np.empty((state.elements, 3, 3))
    lame_lambda, lame_mu = state.lame
    _kernels.strain_stress(state.displacement, state.tetrahedra, state.gradient, lame_lambda,
                           lame_mu, strain, stress)
    return strain, stress


def strain_energy(state: ElasticState) -> float:
    """Elastic energy 1/2 sum_e V_e sigma_e : epsilon_e = 1/2 u.K u [J]."""
    strain, stress = strain_stress(state)
    return 0.5 * float(np.einsum("e,eij,eij->", state.volume, stress, strain))


def kinetic_energy(state: ElasticState, velocity: np.ndarray | None = None) -> float:
    """1/2 sum_n m_n |v_n|^2 [J] (of ``velocity``, default the state's)."""
    velocity = state.velocity if velocity is None else velocity
    return 0.5 * float(np.einsum("n,ni,ni->", state.mass, velocity, velocity))


def element_groups(groups, elements: int) -> tuple[np.ndarray, np.ndarray]:
    """The CSR (``group_start`` (k + 1,) int64, ``group_element`` int32) of k element
    groups given as sequences of element indices; InputError on an empty group or an
    index outside 0..elements - 1."""
    arrays = [np.asarray(group, dtype=np.int64).ravel() for group in groups]
    for index, group in enumerate(arrays):
        if group.size == 0:
            raise InputError(f"element group {index} is empty")
        if group.min() < 0 or group.max() >= elements:
            raise InputError(f"element group {index} refers to elements outside 0..{elements - 1}")
    group_start = np.zeros(len(arrays) + 1, np.int64)
    np.cumsum([group.size for group in arrays], out=group_start[1:])
    group_element = (np.concatenate(arrays) if arrays else np.zeros(0)).astype(np.int32)
    return group_start, group_element


def mean_axial_stress(state: ElasticState, group_start: np.ndarray,
                      group_element: np.ndarray) -> np.ndarray:
    """Volume-weighted mean sigma_xx [Pa] of each element group, shape (k,).

    The groups are the CSR of :func:`element_groups` (each group gathers its own
    elements in a fixed order, so the result does not depend on the thread count).
    """
    if group_start.dtype != np.int64 or group_element.dtype != np.int32:
        raise InputError("element groups must come from element_groups (int64 starts, "
                         "int32 elements)")
    if group_start[-1] != len(group_element) or (len(group_element)
                                                 and group_element.max() >= state.elements):
        raise InputError("element groups do not match this state's elements")
    result = np.empty(len(group_start) - 1)
    lame_lambda, lame_mu = state.lame
    _kernels.group_axial_stress(state.displacement, state.tetrahedra, state.gradient,
                                state.volume, lame_lambda, lame_mu, group_start,
                                group_element, result)
    return result
