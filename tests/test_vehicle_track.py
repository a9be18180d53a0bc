"""Track geometry against closed forms: circle, clothoid (Fresnel integrals), cant, frames, projection."""
import numpy as np
import pytest
from scipy.special import fresnel

from vehicle_component import ParameterError, Track, TrackParameters


def test_full_curve_is_a_circle_about_the_documented_centre():
    tr = Track()  # default: full curve R 5500 m, left, cant 95 mm
    assert tr.curve_center_m == pytest.approx((0.0, 5500.0), abs=1e-9)
    assert tr.curve_radius_m == pytest.approx(5500.0)
    s = np.linspace(-150.0, 3000.0, 777)
    x, y, psi, k = tr.centreline(s)
    assert np.allclose(np.hypot(x - 0.0, y - 5500.0), 5500.0, atol=1e-9, rtol=0)
    assert np.allclose(psi, s / 5500.0, atol=1e-13)
    assert np.allclose(k, 1 / 5500.0)
    # cant: right rail raised by 95 mm over a 1.5 m base, the track frame rolls towards the centre
    phi = tr.cant_angle_rad(s)
    assert np.allclose(phi, -np.arcsin(0.095 / 1.5))
    origin, T = tr.frames(s)
    assert np.allclose(np.einsum("nji,njk->nik", T, T), np.eye(3), atol=1e-14)
    right_rail = origin + np.einsum("nij,j->ni", T, [0.0, -0.75, 0.0])
    left_rail = origin + np.einsum("nij,j->ni", T, [0.0, 0.75, 0.0])
    assert np.allclose(right_rail[:, 2] - left_rail[:, 2], 0.095, atol=1e-12)
    # the left (inner) rail lies closer to the curve centre
    assert np.all(np.hypot(left_rail[:, 0], left_rail[:, 1] - 5500) < np.hypot(right_rail[:, 0], right_rail[:, 1] - 5500))


def test_clothoid_matches_fresnel_integrals_and_joins_the_circle():
    R, L, L0 = 1000.0, 120.0, 50.0
    tr = Track(TrackParameters(curve_radius_m=R, cant_m=0.1, straight_length_m=L0, transition_length_m=L,
                               length_m=600.0, grid_step_m=1.0))
    s = np.linspace(L0, L0 + L, 97)
    x, y, psi, k = tr.centreline(s)
    u = s - L0
    assert np.allclose(psi, u**2 / (2 * R * L), atol=1e-12)
    assert np.allclose(k, u / (R * L), atol=1e-12)
    # clothoid x + i y = a*sqrt(pi) * (C(t) + i S(t)), t = u / (a sqrt(pi)), a = sqrt(2 R L)
    a = np.sqrt(2 * R * L)
    t = u * np.sqrt(2 / np.pi) / a
    S_, C_ = fresnel(t)
    xc = L0 + a * np.sqrt(np.pi / 2) * C_
    yc = a * np.sqrt(np.pi / 2) * S_
    assert np.allclose(x, xc, atol=2e-7) and np.allclose(y, yc, atol=2e-7)
    # cant ramps linearly, then stays
    assert tr.cant_angle_rad(np.array([L0 - 1]))[0] == 0.0
    assert tr.cant_angle_rad(np.array([L0 + L / 2]))[0] == pytest.approx(-0.5 * np.arcsin(0.1 / 1.5))
    # beyond the transition: a circle about curve_center_m
    xC, yC = tr.curve_center_m
    s2 = np.linspace(L0 + L, L0 + L + 300.0, 50)
    x2, y2, _, _ = tr.centreline(s2)
    assert np.allclose(np.hypot(x2 - xC, y2 - yC), R, atol=1e-6)


def test_projection_recovers_arc_length_and_offset():
    tr = Track(TrackParameters(curve_radius_m=800.0, straight_length_m=20.0, transition_length_m=60.0,
                               length_m=500.0))
    s_true = np.array([5.0, 35.0, 79.0, 200.0])
    x, y, psi, _ = tr.centreline(s_true)
    off = np.array([1.3, -0.7, 0.02, -2.5])
    p = np.stack([x - off * np.sin(psi), y + off * np.cos(psi), np.zeros(4)], axis=1)
    s = tr.project(p, s_true + 3.0, iterations=4)
    assert np.allclose(s, s_true, atol=1e-9)


def test_bad_track_parameters_are_named():
    with pytest.raises(ParameterError, match="cant_m"):
        Track(TrackParameters(cant_m=2.0))
    with pytest.raises(ParameterError, match="unknown track parameter"):
        TrackParameters().set_value("track.radius", 3.0)


def test_scalar_heading_follows_the_closed_form_on_straight_clothoid_and_circle():
    """Track.heading_at_rad (Python floats, the per-step speed output) against the closed forms: 0 on the
    straight, u²/(2RL) on the clothoid, L/(2R) + (s − L0 − L)/R on the circle; and equal to heading_rad."""
    R, L, L0 = 1000.0, 120.0, 50.0
    tr = Track(TrackParameters(curve_radius_m=R, cant_m=0.1, straight_length_m=L0, transition_length_m=L,
                               length_m=600.0, grid_step_m=1.0))
    for s in (10.0, 49.5, 50.0, 77.3, 140.0, 170.0, 233.7, 480.2):
        u = min(max(s - L0, 0.0), L)
        exact = u * u / (2 * R * L) + max(s - L0 - L, 0.0) / R
        assert tr.heading_at_rad(s) == pytest.approx(exact, abs=1e-12), s
        assert tr.heading_at_rad(s) == pytest.approx(float(tr.heading_rad(np.array([s]))[0]), abs=1e-15), s
