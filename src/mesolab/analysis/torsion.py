"""Twist, torque and Saint-Venant's torsion of a rectangular lattice bar.

A bar of cross-section a x b (a >= b) and length L twisted by theta carries, in
Saint-Venant's elastic solution (Timoshenko & Goodier, Theory of Elasticity, Sect. 109),

    T = beta G a b^3 theta / L,        tau_max = k1 G b theta / L                   (1)

at the middle of the long sides, with

    beta = 1/3 [1 - 192/pi^5 (b/a) sum_{n odd} tanh(n pi a / 2b) / n^5]
    k1   = 1 - 8/pi^2 sum_{n odd} 1 / (n^2 cosh(n pi a / 2b))

(square: beta = 0.1406, k1 = 0.675, tau_max = T / (0.208 a^3)). A torsion run reports
the surface strain gamma_max = k1 b theta / L and the stress tau_max = k1 T / (beta a
b^2), so that the elastic slope tau_max / gamma_max is the G of Eq. (1) whatever the
section's aspect: the lattice's shear modulus in torsion.

The torque is that of the balanced internal forces of :mod:`mesolab.analysis.forces`
(Eq. 2 there, node by node): the moment about the axis of the forces the machine applies
to a group's nodes, which is zero under a rigid motion and equal and opposite at the two
ends of a bar at rest.
"""

from __future__ import annotations

import numpy as np

from mesolab.analysis.forces import GroupForce

#: terms of the Saint-Venant series (n = 1, 3, ..., 2 TERMS - 1): the tanh and cosh
#: series converge as n^-5 and exponentially, so 50 terms give double precision
SERIES_TERMS = 50


def saint_venant(a: float, b: float) -> tuple[float, float]:
    """beta and k1 of Eq. (1) for a rectangle with sides ``a``, ``b`` (any order), m.

    Returns
    -------
    beta, k1 : float
        T = beta G a b^3 theta / L and tau_max = k1 G b theta / L, with a the longer
        and b the shorter side.
    """
    if not (a > 0 and b > 0):
        raise ValueError(f"section sides must be > 0 m (got {a}, {b})")
    a, b = max(a, b), min(a, b)
    n = np.arange(1, 2 * SERIES_TERMS, 2, dtype=float)
    x = n * np.pi * a / (2.0 * b)
    beta = (1.0 - 192.0 / np.pi**5 * (b / a) * np.sum(np.tanh(x) / n**5)) / 3.0
    # 1 / cosh(x) without overflow for long, thin sections
    k1 = 1.0 - 8.0 / np.pi**2 * np.sum(2.0 * np.exp(-x) / (1.0 + np.exp(-2.0 * x)) / n**2)
    return float(beta), float(k1)


def twist_angle(initial: np.ndarray, current: np.ndarray, centre: np.ndarray,
                axis: np.ndarray) -> float:
    """Rotation of a group of nodes about ``axis`` through ``centre``, rad.

    The least-squares angle atan2(sum (r0 x r).axis, sum r0.r) of the nodes' positions
    relative to the axis, projected on the plane normal to it (nodes on the axis do not
    count).
    """
    axis = np.asarray(axis, float)
    r0 = initial - centre
    r = current - centre
    r0 = r0 - np.outer(r0 @ axis, axis)
    r = r - np.outer(r @ axis, axis)
    return float(np.arctan2(np.sum(np.cross(r0, r) @ axis), np.sum(r0 * r)))


class GroupTorque(GroupForce):
    """Torque in N m the machine applies to a node group about an axis (Eq. 2 of
    :mod:`mesolab.analysis.forces`, node by node).

    Parameters
    ----------
    state : LatticeState
        The running 3D state; its ``align`` array is read at every :meth:`measure`.
    table : ndarray
        Material table (columns 0: k_l, 6: E).
    nodes : ndarray of int
        The group's nodes.
    centre, axis : ndarray
        A point of the axis (m) and its unit direction.
    area_factor : float
        ``a`` of :func:`mesolab.analysis.forces.force_area`, m^2.
    """

    def __init__(self, state, table: np.ndarray, nodes: np.ndarray, centre: np.ndarray,
                 axis: np.ndarray, area_factor: float):
        super().__init__(state, table, nodes, axis, area_factor)
        # the beam's end in the group, where its force acts on the group
        b = self.beams
        self.node = np.where(self.sign > 0, state.node_b[b], state.node_a[b])
        self.centre = np.asarray(centre, float)

    def measure(self) -> float:
        """Torque about the axis, N m (positive counter-clockwise about ``axis``)."""
        arm = self.state.position[self.node] - self.centre
        return float(-self.scale * np.sum(np.cross(arm, self.beam_forces()) @ self.direction))
