"""A plain Python reference of the Lattice Geometrical Model, to test the fast kernels.

A literal, element-by-element transcription of the original algorithm
(``LatticeLaw::action`` of the 2007 YADE code, Eq. 4.10-4.17), written independently of
the compiled kernels:

* scatter form: springs and beams add into node and beam accumulators;
* the beam direction is the original's u = (X_A - X_B)/|X_A - X_B|;
* the plane normal as the original's pair (last cross product, flip flag), also in 2D
  (the 2D kernel uses a signed ``atan2`` about z); the planar angle is signed about the
  flag-oriented normal (the kernels' improvement on ``+-acos``, see ``_kernels3d``);
* off-plane angles by ``acos`` with the sign of (p x t).u (the thesis's block diagram);
* t carried from the old to the new beam direction by an axis-angle quaternion;
* beam orientation as a quaternion built from the frame [u, t, u x t], and R from the
  quaternion increment (Eq. 4.14) instead of the kernels' frame projection;
* W from the change of the beam centre (Eq. 4.13) instead of the node displacements.

The only intentional alignment with the kernels is the order in which springs are
visited (node by node, beam pairs in order) and that each beam keeps one product of
rotations per end, combined as end A times end B: quaternion products do not commute,
so any other order differs at second order in the (tiny) angles.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

TWO_PI = 2.0 * math.pi


def _wrap(angle):
    while angle > math.pi:
        angle -= TWO_PI
    while angle < -math.pi:
        angle += TWO_PI
    return angle


def _unit(v):
    return v / np.linalg.norm(v)


def _qmul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw])


def _qaxis(axis, angle):
    return np.concatenate(([math.cos(angle / 2)], np.asarray(axis) * math.sin(angle / 2)))


def _qrotate(q, v):
    # q v q^-1 with v as a pure quaternion
    p = _qmul(_qmul(q, np.concatenate(([0.0], v))), q * np.array([1, -1, -1, -1]))
    return p[1:]


def _qframe(u, t):
    matrix = np.column_stack((u, t, np.cross(u, t)))
    x, y, z, w = Rotation.from_matrix(matrix).as_quat()
    return np.array([w, x, y, z])


def _angle(a, b):
    # the unsigned angle, accurate also near 0 and pi (acos loses half the digits there)
    return math.atan2(float(np.linalg.norm(np.cross(a, b))), float(np.dot(a, b)))


def _perpendicular(u):
    axis = np.eye(3)[int(np.argmin(np.abs(u)))]
    return _unit(np.cross(u, axis))


def _off_plane(u, p, t):
    # angle from p to t about u; p is first projected on the plane normal to u (a stale
    # p of a near-parallel pair is not exactly normal to u)
    p = _unit(p - np.dot(p, u) * u)
    angle = _angle(t, p)
    return angle if np.dot(np.cross(p, t), u) >= 0 else -angle


class ReferenceLattice:
    """The reference model on a small lattice (positions padded to 3D)."""

    def __init__(self, position, beams, table, boundary, fracture=True, torsion=None):
        self.dimension = position.shape[1]
        self.X = np.zeros((len(position), 3))
        self.X[:, : self.dimension] = position
        self.A = [int(a) for a in beams[:, 0]]
        self.B = [int(b) for b in beams[:, 1]]
        self.table = np.asarray(table, float)
        self.fracture = fracture
        self.torsion = (self.dimension == 3 and bool(np.any(self.table[:, 3] > 0))
                        if torsion is None else torsion)
        self.boundary = boundary
        self.alive = [True] * len(self.A)
        self.broken_step = [-1] * len(self.A)
        self.phase = [0] * len(self.A)
        self.step = 0
        self.d0, self.d, self.u, self.t, self.centre, self.q = [], [], [], [], [], []
        for i in range(len(self.A)):
            v = self.X[self.A[i]] - self.X[self.B[i]]
            self.d0.append(float(np.linalg.norm(v)))
            self.d.append(self.d0[-1])
            self.u.append(v / self.d0[-1])
            self.t.append(_perpendicular(self.u[-1]))
            self.centre.append(0.5 * (self.X[self.A[i]] + self.X[self.B[i]]))
            self.q.append(_qframe(self.u[-1], self.t[-1]))
        self.dW = [np.zeros(3) for _ in self.A]
        self.dq = [np.array([1.0, 0, 0, 0]) for _ in self.A]
        # springs, node by node, beam pairs in order of beam index
        at_node = [[] for _ in range(len(self.X))]
        for i in range(len(self.A)):
            at_node[self.A[i]].append(i)
            at_node[self.B[i]].append(i)
        self.springs = []
        for node, beam_list in enumerate(at_node):
            beam_list.sort()
            for p in range(len(beam_list)):
                for q in range(p + 1, len(beam_list)):
                    c, d = beam_list[p], beam_list[q]
                    cross = np.cross(self.u[c], self.u[d])
                    normal = (cross / np.linalg.norm(cross) if np.linalg.norm(cross) > 1e-12
                              else _perpendicular(self.u[c]))
                    self.springs.append({
                        "node": node, "c": c, "d": d, "alpha0": _angle(self.u[c], self.u[d]),
                        "last": normal, "swap": False,
                        "beta0": (_off_plane(self.u[c], normal, self.t[c]),
                                  _off_plane(self.u[d], normal, self.t[d])),
                        "last_diff": [0.0, 0.0], "swirl": [0, 0]})

    def _end(self, beam, node):
        return 0 if self.A[beam] == node else 1

    def _bending_stiffness(self, m, strain):
        tension, compression, limit = self.table[m, 1], self.table[m, 2], self.table[m, 4] / 3
        if strain <= -limit:
            return compression
        if strain >= limit:
            return tension
        return 0.5 * (tension + compression) + 0.5 * (tension - compression) * strain / limit

    def advance(self, n_steps):
        for _ in range(n_steps):
            self._step()
            self.step += 1

    def _step(self):
        n_beams = len(self.A)
        count = [0] * n_beams
        for s in self.springs:
            if self.alive[s["c"]] and self.alive[s["d"]]:
                count[s["c"]] += 1
                count[s["d"]] += 1
        identity = np.array([1.0, 0, 0, 0])
        bend = [[identity.copy(), identity.copy()] for _ in range(n_beams)]
        twist = [[identity.copy(), identity.copy()] for _ in range(n_beams)]
        omega = [0.0] * n_beams
        for s in self.springs:
            c, d = s["c"], s["d"]
            if not (self.alive[c] and self.alive[d]):
                continue
            ec, ed = self._end(c, s["node"]), self._end(d, s["node"])
            cross = np.cross(self.u[c], self.u[d])
            sin2 = float(np.dot(cross, cross))
            if sin2 > 1e-4:
                if np.dot(cross, s["last"]) < 0:
                    s["swap"] = not s["swap"]
                s["last"] = cross / math.sqrt(sin2)
            flip = -1.0 if s["swap"] else 1.0
            p = flip * s["last"]  # the normal with continuous orientation
            if sin2 > 1e-4:  # signed angle about the oriented normal
                plane_angle = math.atan2(float(np.dot(cross, p)),
                                         float(np.dot(self.u[c], self.u[d])))
                axis = p
            else:  # near-parallel: unsigned angle about the actual bending axis
                plane_angle = _angle(self.u[c], self.u[d])
                axis = cross / math.sqrt(sin2) if sin2 > 0 else p
            difference = _wrap(plane_angle - s["alpha0"])
            if sin2 == 0:
                difference = 0.0
            bend[c][ec] = _qmul(bend[c][ec], _qaxis(axis, difference / count[c]))
            bend[d][ed] = _qmul(bend[d][ed], _qaxis(axis, -difference / count[d]))
            if not self.torsion:
                continue
            same_flow = not (self.A[c] == self.A[d] or self.B[c] == self.B[d])
            f = -1.0 if same_flow else 1.0
            off_c = _off_plane(self.u[c], p, self.t[c])
            off_d = _off_plane(self.u[d], p, self.t[d])
            diff_c = _wrap(s["beta0"][0] - off_c)
            diff_d = _wrap(s["beta0"][1] - off_d)
            torsion_c = _wrap(diff_c + f * diff_d)
            torsion_d = _wrap(f * torsion_c)
            for k, diff in enumerate((diff_c, diff_d)):
                if s["last_diff"][k] > 3.0 and diff < -3.0:
                    s["swirl"][k] += 1
                if s["last_diff"][k] < -3.0 and diff > 3.0:
                    s["swirl"][k] -= 1
            s["last_diff"] = [float(np.float32(diff_c)), float(np.float32(diff_d))]
            twist_c = (diff_c + TWO_PI * s["swirl"][0]) * sin2
            twist_d = (diff_d + TWO_PI * s["swirl"][1]) * sin2
            omega[c] += 0.5 * (twist_c + torsion_c) / count[c]
            omega[d] += 0.5 * (twist_d + torsion_d) / count[d]
            twist[c][ec] = _qmul(twist[c][ec], _qaxis(self.u[d], (f * twist_c - torsion_d) / count[c]))
            twist[d][ed] = _qmul(twist[d][ed], _qaxis(self.u[c], (f * twist_d - torsion_c) / count[d]))
        n_nodes = len(self.X)
        inc = np.zeros((n_nodes, 3))
        n_sum = np.zeros(n_nodes)
        al = np.zeros((n_nodes, 3))
        k_sum = np.zeros(n_nodes)
        for i in range(n_beams):
            if not self.alive[i]:
                continue
            m = self.phase[i]
            strain = (self.d[i] - self.d0[i]) / self.d0[i]
            if self.fracture and (strain > self.table[m, 4] or strain < -self.table[m, 5]):
                self.alive[i] = False
                self.broken_step[i] = self.step
                omega[i] = 0.0
                continue
            a, b = self.A[i], self.B[i]
            n_sum[a] += 1
            n_sum[b] += 1
            half = 0.5 * self.d[i] * self.u[i]
            rot = _qrotate(self.dq[i], half) - half
            inc[a] += self.dW[i] + rot
            inc[b] += self.dW[i] - rot
            k_l = self.table[m, 0]
            D = self.u[i] * (self.d[i] - self.d0[i])
            k_sum[a] += k_l / self.d0[i]
            k_sum[b] += k_l / self.d0[i]
            al[a] -= D * k_l / self.d0[i]
            al[b] += D * k_l / self.d0[i]
            if count[i] == 0:
                omega[i] = 0.0
                continue
            v = self.d[i] * self.u[i]
            k_b = self._bending_stiffness(m, strain)
            q = _qmul(bend[i][0], bend[i][1])
            q = q / np.linalg.norm(q)
            k_sum[a] += k_b / self.d0[i]
            k_sum[b] += k_b / self.d0[i]
            al[a] += (_qrotate(q, v) - v) * k_b / self.d0[i]
            al[b] += (_qrotate(q, -v) + v) * k_b / self.d0[i]
            if self.torsion:
                k_t = self.table[m, 3]
                q = _qmul(twist[i][0], twist[i][1])
                q = q / np.linalg.norm(q)
                k_sum[a] += k_t / self.d0[i]
                k_sum[b] += k_t / self.d0[i]
                al[a] += (_qrotate(q, v) - v) * k_t / self.d0[i]
                al[b] += (_qrotate(q, -v) + v) * k_t / self.d0[i]
            else:
                omega[i] = 0.0
        self.last_omega = list(omega)
        self.last_twist = [(_qmul(a, b) / np.linalg.norm(_qmul(a, b))) for a, b in twist]
        group, mode, vector, axis, centre, angle = self.boundary
        for j in range(n_nodes):
            move = np.zeros(3)
            if n_sum[j] > 0:
                move = inc[j] / n_sum[j] + al[j] / k_sum[j]
            g = group[j]
            if g >= 0:
                vec = np.zeros(3)
                vec[: self.dimension] = vector[g]
                ax = np.zeros(3)
                ax[: self.dimension] = axis[g]
                if mode[g] == 0:
                    move = move + np.dot(vec - move, ax) * ax
                elif mode[g] == 1:
                    move = vec
                else:
                    rotation_axis = ax if self.dimension == 3 else np.array([0.0, 0, 1])
                    cen = np.zeros(3)
                    cen[: self.dimension] = centre[g]
                    r = self.X[j] - cen
                    move = _qrotate(_qaxis(rotation_axis, angle[g]), r) - r + vec
            self.X[j] += move
        for i in range(n_beams):
            if not self.alive[i]:
                continue
            a, b = self.A[i], self.B[i]
            centre_new = 0.5 * (self.X[a] + self.X[b])
            v = self.X[a] - self.X[b]
            u_old = self.u[i]
            self.d[i] = float(np.linalg.norm(v))
            self.u[i] = v / self.d[i]
            turn = np.cross(u_old, self.u[i])
            if np.linalg.norm(turn) > 0 and np.dot(u_old, self.u[i]) > -0.999999:
                align = _qaxis(_unit(turn), _angle(u_old, self.u[i]))
                t = _qrotate(align, self.t[i])
            else:
                t = self.t[i]
            t = t - np.dot(self.u[i], t) * self.u[i]
            t = _qrotate(_qaxis(self.u[i], omega[i]), t)
            self.t[i] = t / np.linalg.norm(t)
            q_new = _qframe(self.u[i], self.t[i])
            self.dW[i] = centre_new - self.centre[i]
            self.dq[i] = _qmul(q_new, self.q[i] * np.array([1, -1, -1, -1]))
            self.centre[i] = centre_new
            self.q[i] = q_new

    def positions(self):
        return self.X[:, : self.dimension].copy()
