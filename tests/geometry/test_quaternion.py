"""Compiled quaternion helpers against SciPy's independent rotations (App. C)."""

import numba
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from mesolab.geometry import quaternion as q


def _scipy(quat):
    w, x, y, z = quat
    return Rotation.from_quat([x, y, z, w])


@pytest.fixture
def rng():
    return np.random.default_rng(7)


def _random_axis_angle(rng, small=False):
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = rng.uniform(-1e-3, 1e-3) if small else rng.uniform(-2 * np.pi, 2 * np.pi)
    return axis, angle


@pytest.mark.parametrize("small", [False, True])
def test_axis_angle_and_rotation_match_scipy(rng, small):
    for _ in range(50):
        axis, angle = _random_axis_angle(rng, small)
        quat = q.from_axis_angle(*axis, angle)
        vector = rng.normal(size=3)
        expected = Rotation.from_rotvec(axis * angle).apply(vector)
        np.testing.assert_allclose(q.rotate(quat, *vector), expected, rtol=0, atol=1e-14)
        # the Taylor branch for small angles is exact to double precision
        np.testing.assert_allclose(quat, (np.cos(angle / 2), *(axis * np.sin(angle / 2))),
                                   rtol=0, atol=2e-16)


def test_product_conjugate_and_matrices_match_scipy(rng):
    for _ in range(50):
        a = q.from_axis_angle(*_random_axis_angle(rng)[0], rng.uniform(-3, 3))
        b = q.from_axis_angle(*_random_axis_angle(rng)[0], rng.uniform(-3, 3))
        product = q.multiply(a, b)
        expected = (_scipy(a) * _scipy(b)).as_matrix()
        np.testing.assert_allclose(np.reshape(q.to_matrix(product), (3, 3)), expected,
                                   atol=1e-14)
        identity = q.multiply(a, q.conjugate(a))
        np.testing.assert_allclose(identity, q.IDENTITY, atol=1e-15)
        back = q.from_matrix(*np.ravel(_scipy(a).as_matrix()))
        # q and -q are the same rotation
        sign = np.sign(np.dot(back, a))
        np.testing.assert_allclose(np.array(back) * sign, a, atol=1e-14)


def test_from_matrix_is_safe_near_half_turns():
    # the branch on the largest diagonal term keeps precision where the trace is ~ -1
    for axis in np.eye(3):
        for angle in (np.pi, np.pi - 1e-9, -np.pi + 1e-7):
            matrix = Rotation.from_rotvec(axis * angle).as_matrix()
            quat = q.from_matrix(*matrix.ravel())
            np.testing.assert_allclose(np.reshape(q.to_matrix(quat), (3, 3)), matrix,
                                       atol=1e-14)
            assert np.linalg.norm(quat) == pytest.approx(1.0, abs=1e-15)


def test_helpers_compile_inside_kernels():
    @numba.njit
    def turn(vector, axis, angle):
        return q.rotate(q.normalise(q.from_axis_angle(axis[0], axis[1], axis[2], angle)),
                        vector[0], vector[1], vector[2])

    result = turn(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]), np.pi / 2)
    np.testing.assert_allclose(result, (0.0, 1.0, 0.0), atol=1e-15)
