"""Forces in N at boundary node groups, consistent with the stress of ``stress.py``.

The lattice has no forces (Sect. 4.8). Eq. 4.24 gives a section force
F = A * sum_i eps_i (n_i . n_A) k_l,i E_i up to the area factor; ``stress.py`` fixes that
factor so that sigma = sum k_l E eps |n.n_A| / (lambda sum k_l) has the elastic slope E.
Here every beam carries the axial force

    f_i = a k_l,i E_i eps_i,     a = A_sec / sum_{j in sec} k_l,j |n_j . n_A|^3     (m^2)

where the sum runs over the beams crossing a reference section of area A_sec (2D: width
times ``thickness``; 3D: the section's area) with unit normal n_A. For a uniform
macroscopic strain eps along n_A without lateral strain each crossing beam has strain
eps (n.n_A)^2, so sum_sec f_i (n_i.n_A) = A_sec * (the stress of stress.py with the
affine lambda = sum k_l |c|^3 / sum k_l): forces and stresses use one beam-force
definition. (The runner's calibrated lambda also contains the lateral contraction; for
the default p = 0.6 lattice it is within a few per cent of the affine one, see
tests/lattice/test_chapter5_bending.py.)

The force a group of constrained nodes receives from the machine, along a unit
direction d, balances the beams that join the group to the rest of the specimen:

    F = - sum_{beams i with one end in the group} f_i (u_i . d),

u_i the unit vector from the group node to the beam's other end (a tensile beam pulls
the node inwards, so the machine pulls outwards). Beams inside the group cancel and are
left out; removed beams carry nothing.
"""

from __future__ import annotations

import numpy as np

from mesolab.analysis.stress import crossing_beams


def force_area(state, table: np.ndarray, point: np.ndarray, normal: np.ndarray,
               area: float) -> float:
    """The factor ``a`` of the module docstring, m^2 (per unit k_l E eps)."""
    beams = crossing_beams(state.position, state.node_a, state.node_b, point, normal)
    if len(beams) == 0:
        return float("nan")
    cosine = np.abs(state.direction[beams] @ normal)
    return float(area / np.sum(table[state.phase[beams], 0] * cosine**3))


class GroupForce:
    """Force in N on one boundary node group along a fixed direction (see module)."""

    def __init__(self, state, table: np.ndarray, nodes: np.ndarray, direction: np.ndarray,
                 area_factor: float):
        member = np.zeros(state.n_nodes, dtype=bool)
        member[nodes] = True
        in_a = member[state.node_a]
        in_b = member[state.node_b]
        self.beams = np.flatnonzero(in_a ^ in_b)
        # +1: node A is in the group, so u (group -> other end) = +n
        self.sign = np.where(in_a[self.beams], 1.0, -1.0)
        phase = state.phase[self.beams]
        self.stiffness = area_factor * table[phase, 0] * table[phase, 6]
        self.direction = np.asarray(direction, float)
        self.state = state

    def measure(self) -> float:
        """Force the machine applies to the group along ``direction``, N."""
        s = self.state
        b = self.beams
        strain = np.where(s.alive[b], (s.length[b] - s.initial_length[b])
                          / s.initial_length[b], 0.0)
        along = (s.direction[b] @ self.direction) * self.sign
        return float(-np.sum(self.stiffness * strain * along))
