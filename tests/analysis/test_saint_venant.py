"""Saint-Venant's torsion coefficients and the twist of a node group
(mesolab.analysis.torsion), against tabulated values and rigid rotations."""

from __future__ import annotations

import numpy as np
import pytest

from mesolab.analysis.torsion import saint_venant, twist_angle


@pytest.mark.parametrize("ratio, beta, alpha", [
    # Timoshenko & Goodier, Theory of Elasticity, Sect. 109, table: a/b, k1 = beta
    # (T = beta G a b^3 theta/L) and k = alpha (tau_max = T / (alpha a b^2))
    (1.0, 0.141, 0.208), (1.5, 0.196, 0.231), (2.0, 0.229, 0.246),
    (3.0, 0.263, 0.267), (5.0, 0.291, 0.291), (10.0, 0.312, 0.312),
])
def test_coefficients_match_the_table(ratio, beta, alpha):
    b_, k1 = saint_venant(ratio * 0.02, 0.02)
    assert b_ == pytest.approx(beta, abs=6e-4)
    assert b_ / k1 == pytest.approx(alpha, abs=6e-4)


def test_coefficients_reach_the_thin_strip_limit_and_ignore_the_side_order():
    beta, k1 = saint_venant(1000.0, 1.0)
    assert beta == pytest.approx(1 / 3, rel=1e-3) and k1 == pytest.approx(1.0, rel=1e-9)
    assert saint_venant(0.01, 0.03) == saint_venant(0.03, 0.01)
    with pytest.raises(ValueError, match="sides must be > 0"):
        saint_venant(0.0, 0.01)


def test_twist_of_a_rigidly_rotated_group_is_its_angle_about_any_point_of_the_axis():
    rng = np.random.default_rng(1)
    points = rng.uniform(0.0, 1.0, (40, 3))
    angle = 0.013
    c, s = np.cos(angle), np.sin(angle)
    centre = np.array([0.5, 0.5, 0.0])
    turned = (points - centre) @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]).T + centre
    shifted = turned + [0.0, 0.0, 0.2]  # an axial shift adds no twist
    for point in (centre, centre + [0.0, 0.0, 3.0]):
        assert twist_angle(points, shifted, point, [0, 0, 1.0]) == pytest.approx(angle)
    assert twist_angle(points, turned, centre, [0, 0, -1.0]) == pytest.approx(-angle)
