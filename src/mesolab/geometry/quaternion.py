"""Quaternions as compiled helpers for kernels (thesis App. C).

A quaternion is a tuple ``(w, x, y, z)`` of floats, ``w`` the scalar part. All functions
are Numba ``njit(inline="always")`` so that kernels call them without overhead; they also
work from plain Python (for tests and the reference implementation).
"""

from __future__ import annotations

import math

import numba

IDENTITY = (1.0, 0.0, 0.0, 0.0)


#: Below this half angle (rad) sin and cos come from their Taylor series, which are then
#: exact to double precision (next terms: h^6/720 < 1e-19, h^7/5040 relative < 1e-21).
SMALL_HALF_ANGLE = 2e-3


@numba.njit(cache=True, inline="always")
def from_axis_angle(ax, ay, az, angle):
    """Rotation by ``angle`` (rad) about the unit axis (ax, ay, az) (Sect. C.4).

    The lattice's per-step rotations are tiny (1e-8 to 1e-4 rad); for them the Taylor
    series replace ``sin`` and ``cos``, a large part of the cost of a spring update.
    """
    half = 0.5 * angle
    if abs(half) < SMALL_HALF_ANGLE:
        h2 = half * half
        c = 1.0 - h2 * (0.5 - h2 * (1.0 / 24.0))
        s = half * (1.0 - h2 * (1.0 / 6.0 - h2 * (1.0 / 120.0)))
    else:
        c = math.cos(half)
        s = math.sin(half)
    return (c, ax * s, ay * s, az * s)


@numba.njit(cache=True, inline="always")
def multiply(a, b):
    """Hamilton product a*b: the rotation b followed by a (Sect. C.3)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


@numba.njit(cache=True, inline="always")
def conjugate(q):
    """Conjugate; the inverse of a unit quaternion (Sect. C.2)."""
    return (q[0], -q[1], -q[2], -q[3])


@numba.njit(cache=True, inline="always")
def rotate(q, vx, vy, vz):
    """Rotate the vector v by the unit quaternion q, q v q^-1 (Eq. C.6), via
    ``v + 2 w (u x v) + 2 u x (u x v)``, cheaper than two products."""
    w, ux, uy, uz = q
    cx = uy * vz - uz * vy
    cy = uz * vx - ux * vz
    cz = ux * vy - uy * vx
    return (vx + 2.0 * (w * cx + uy * cz - uz * cy),
            vy + 2.0 * (w * cy + uz * cx - ux * cz),
            vz + 2.0 * (w * cz + ux * cy - uy * cx))


@numba.njit(cache=True, inline="always")
def normalise(q):
    """Unit quaternion in the direction of q (guards against drift of long products)."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


@numba.njit(cache=True, inline="always")
def from_matrix(m00, m01, m02, m10, m11, m12, m20, m21, m22):
    """Unit quaternion of a rotation matrix, by the numerically safe branch on the largest
    diagonal term (Shepperd's method, Sect. C.5.2)."""
    trace = m00 + m11 + m22
    if trace > 0.0:
        s = 2.0 * math.sqrt(trace + 1.0)
        return (0.25 * s, (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s)
    if m00 > m11 and m00 > m22:
        s = 2.0 * math.sqrt(1.0 + m00 - m11 - m22)
        return ((m21 - m12) / s, 0.25 * s, (m01 + m10) / s, (m02 + m20) / s)
    if m11 > m22:
        s = 2.0 * math.sqrt(1.0 + m11 - m00 - m22)
        return ((m02 - m20) / s, (m01 + m10) / s, 0.25 * s, (m12 + m21) / s)
    s = 2.0 * math.sqrt(1.0 + m22 - m00 - m11)
    return ((m10 - m01) / s, (m02 + m20) / s, (m12 + m21) / s, 0.25 * s)


@numba.njit(cache=True, inline="always")
def to_matrix(q):
    """Rotation matrix of a unit quaternion, as 9 floats row by row (Sect. C.6)."""
    w, x, y, z = q
    return (1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y))
