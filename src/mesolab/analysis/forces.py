"""Forces in N at boundary node groups, balanced by the lattice's own update rule.

The lattice has no forces (Sect. 4.8): a node moves by the weighted average of what its
beams "want" (Eq. 4.10). Once the motion has settled the weighted sum vanishes at every
free node,

    sum_i s_i g_i = 0,     g_i = [ -k_l,i eps_i n_i + k_b,i (R(phi_i) v_i - v_i)
                                   + k_t,i (T_i v_i - v_i) ] / d_init,i            (1)

(s_i = +1 at the beam's end B, -1 at end A; the D, B and T terms of Eq. 4.10, i.e. the
kernels' ``align`` array), so the g_i are the lattice's internal forces in units of
k_l: equal and opposite at the two ends of a beam, balanced at every free node. The
force a group of constrained nodes receives from the machine along a unit direction d
balances the beams that join the group to the rest of the specimen,

    F = - K sum_{beams i with one end in the group} s_i g_i . d,                   (2)

and the loads on all groups then sum to zero (tested: the load equals the two support
reactions). The Eq. 4.24 form, the axial part -k_l eps n alone, is *not* balanced: the
bending terms carry part of every transverse force, so at a one-node bending load the
axial part is half the force and at a 1.5 g wide group it is 20 % short (measured).

The scale K (N per unit k_l strain) is one number per specimen,

    K = a E_bar,   a = A_sec L_n / sum_all k_l,i d_i (n_i . n_A)^4                (m^2)
                   E_bar = sum_all k_l,i E_i d_i / sum_all k_l,i d_i,   c_i = n_i . n_A

with A_sec the area of a cross-section with unit normal n_A (2D: width times
``thickness``; 3D: the section's area) and L_n the specimen's extent along n_A. The sum
over all beams is the exact average over every section position of the single-section
sum sum_sec k_l |n.n_A|^3 (a beam of length d crosses d |c| of the sections), so a does
not depend on which beams happen to cross one section (about 20 at D = 10 g). Under a
uniform strain eps along n_A without lateral strain (affine, no bending) a section then
carries A_sec E_bar eps (one phase: A_sec E eps, the stress of ``stress.py`` with the
affine lambda; several phases: their k_l d weighted mean modulus). A single K
keeps (2) balanced for any phase mix (per-beam k_l E weights, as in Eq. 4.24, are not:
with Table 5.6's E = 200 GPa k_l they weight beams by k_l^2). Measured on a one-phase
p = 0.6 lattice in uniaxial tension, F/(A eps) is 1.13-1.18 E (the bending springs
stiffen the lattice beyond the affine estimate; 0.94-0.97 E at p = 0.2): that is the
lattice's modulus in these force units, the one to use in elastic checks.
"""

from __future__ import annotations

import numpy as np


def _extent(position: np.ndarray, normal: np.ndarray) -> float:
    along = position @ normal
    return float(along.max() - along.min())


def _fourth_moment(state, table, normal):
    cosine = state.direction @ normal
    return table[state.phase, 0] * state.initial_length * cosine**4


def force_area(state, table: np.ndarray, point: np.ndarray, normal: np.ndarray,
               area: float) -> float:
    """The factor ``a`` of the module docstring, m^2 (force per unit k_l E eps).

    Parameters
    ----------
    state : LatticeState
        Initial (undeformed) state; ``direction`` and ``initial_length`` are used.
    table : ndarray
        Material table (column 0: k_l).
    point : ndarray
        A point of the reference section, m (kept for the call signature; the average
        over all section positions makes it irrelevant).
    normal : ndarray
        Unit normal n_A of the reference section.
    area : float
        Cross-section area A_sec, m^2.
    """
    del point
    normal = np.asarray(normal, float)
    moment = float(np.sum(_fourth_moment(state, table, normal)))
    if not moment > 0:
        return float("nan")
    return float(area * _extent(state.position, normal) / moment)


def mean_modulus(state, table: np.ndarray) -> float:
    """E_bar of the module docstring, Pa (= E for one phase): the k_l d weighted mean,
    the same in every direction."""
    weight = table[state.phase, 0] * state.initial_length
    return float(np.sum(weight * table[state.phase, 6]) / np.sum(weight))


class GroupForce:
    """Force in N on one boundary node group along a fixed direction, Eq. (2).

    Parameters
    ----------
    state : LatticeState
        The running state; its ``align`` array (the g_i of Eq. 1 from the last step)
        is read at every :meth:`measure`.
    table : ndarray
        Material table (columns 0: k_l, 6: E).
    nodes : ndarray of int
        The group's nodes.
    direction : ndarray
        Unit direction of the force the machine applies.
    area_factor : float
        ``a`` from :func:`force_area`, m^2.
    """

    def __init__(self, state, table: np.ndarray, nodes: np.ndarray, direction: np.ndarray,
                 area_factor: float):
        member = np.zeros(state.n_nodes, dtype=bool)
        member[nodes] = True
        in_a = member[state.node_a]
        in_b = member[state.node_b]
        self.beams = np.flatnonzero(in_a ^ in_b)
        # align is end B's share: +1 where the group holds end B, -1 where it holds A
        self.sign = np.where(in_b[self.beams], 1.0, -1.0)
        self.direction = np.asarray(direction, float)
        self.scale = area_factor * mean_modulus(state, table)  # K, N
        self.state = state

    def beam_forces(self) -> np.ndarray:
        """The forces s_i g_i of Eq. (2) that the group's beams exert on it, in units
        of k_l (zero for removed beams), shape (beams, dimension)."""
        s = self.state
        b = self.beams
        return np.where(s.alive[b, None], s.align[b] * self.sign[:, None], 0.0)

    def measure(self) -> float:
        """Force the machine applies to the group along ``direction``, N."""
        return float(-self.scale * np.sum(self.beam_forces() @ self.direction))
