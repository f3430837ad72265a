"""The relative frames of inertial states (rpoplan.orbits): Basilisk's rv2hill numbers, round trips, the axes
tables, and agreement with the truth model's own maps (rpoplan.verify)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpoplan import ScenarioError
from rpoplan.orbits import frame_axes, inertial_to_lvlh, inertial_to_ric, lvlh_to_inertial, ric_to_inertial
from rpoplan.verify import KeplerOrbit, inertial_to_lvc, target_state

# Basilisk, src/architecture/utilities/tests/test_orbitalMotion.py (rv2hill), km and km/s.
RC = [353.38362479494975, 6494.841478640714, 2507.239669788398, -7.073840333019544, -0.5666429544308719,
      2.6565522055197555]
RD = [353.6672082996106, 6494.264242564805, 2507.898786238764, -7.073766857682589, -0.5663665778237081,
      2.65770594819381]
RHO_H = [-0.286371, 0.012113, 0.875157]
RHOP_H = [0.000689358, 0.000620362, 0.000927434]


def test_basilisk_rv2hill():
    s = inertial_to_ric(RC, RD)
    np.testing.assert_allclose(s[:3], RHO_H, rtol=5e-6, atol=5e-7)  # 6 significant figures as printed
    np.testing.assert_allclose(s[3:], RHOP_H, rtol=5e-6)
    back = ric_to_inertial(RC, s)
    np.testing.assert_allclose(back, RD, rtol=1e-12)
    # LVLH (rectilinear) is the same vector in (S, −W, −R)
    lv = inertial_to_lvlh(RC, RD, "rectilinear")
    np.testing.assert_allclose(lv, [s[1], -s[2], -s[0], s[4], -s[5], -s[3]], rtol=0, atol=1e-15)
    np.testing.assert_allclose(lvlh_to_inertial(RC, lv, "rectilinear"), RD, rtol=1e-12)
    cv = inertial_to_lvlh(RC, RD, "curvilinear")
    np.testing.assert_allclose(lvlh_to_inertial(RC, cv, "curvilinear"), RD, rtol=1e-12)


def test_axes_tables():
    # A circular equatorial orbit: r̂ = X, v̂ = Y, ĥ = Z.
    tgt = [7000.0, 0, 0, 0, 7.5, 0]
    np.testing.assert_array_equal(frame_axes("RIC", tgt), np.eye(3))
    np.testing.assert_array_equal(frame_axes("rsw", tgt), np.eye(3))
    np.testing.assert_array_equal(frame_axes("LVLH", tgt), [[0, 1, 0], [0, 0, -1], [-1, 0, 0]])
    np.testing.assert_array_equal(frame_axes("TNW", tgt), [[0, 1, 0], [-1, 0, 0], [0, 0, 1]])
    # With a radial velocity, T follows v, S stays horizontal.
    tnw = frame_axes("TNW", [7000.0, 0, 0, 0.3, 7.5, 0])
    np.testing.assert_allclose(tnw[0], np.array([0.3, 7.5, 0]) / np.hypot(0.3, 7.5))
    np.testing.assert_allclose(frame_axes("RSW", [7000.0, 0, 0, 0.3, 7.5, 0])[1], [0, 1, 0])
    for name in ("LVLH", "RIC", "TNW"):
        M = frame_axes(name, RC)
        np.testing.assert_allclose(M @ M.T, np.eye(3), atol=1e-15)
        assert np.linalg.det(M) == pytest.approx(1.0)
    with pytest.raises(ScenarioError, match="unknown frame 'ECI'"):
        frame_axes("ECI", RC)


@settings(max_examples=60, deadline=None)
@given(e=st.floats(0.0, 0.9), nu=st.floats(-np.pi, np.pi), d=st.lists(st.floats(-20.0, 20.0), min_size=6,
                                                                        max_size=6))
def test_matches_the_truth_models_map(e, nu, d):
    """From inertial states alone, the same LVLH state as verify's map (which knows the orbit), both forms."""
    orb = KeplerOrbit(a=7.0e6 / (1 - e), e=e, theta0=nu)
    T = target_state(orb, 0.0)
    C = T + np.array(d) * [1e3, 1e3, 1e3, 1, 1, 1]
    for frame in ("curvilinear", "rectilinear"):
        a = inertial_to_lvlh(T, C, frame)
        b = inertial_to_lvc(orb, 0.0, C, frame)
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(b).max())
        np.testing.assert_allclose(lvlh_to_inertial(T, a, frame), C, rtol=1e-13, atol=1e-9)


def test_rotation_invariance():
    """A relative state does not depend on the inertial frame: rotating both states leaves it unchanged."""
    c, s = np.cos(0.7), np.sin(0.7)
    Q = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ np.array([[1, 0, 0], [0, c, s], [0, -s, c]])
    rot = lambda X: np.concatenate([Q @ X[:3], Q @ X[3:]])  # noqa: E731
    for f in ("curvilinear", "rectilinear"):
        np.testing.assert_allclose(inertial_to_lvlh(rot(np.array(RC)), rot(np.array(RD)), f),
                                   inertial_to_lvlh(RC, RD, f), rtol=1e-9, atol=1e-13)
