"""Arc fitting: the plane (both forms), the sphere with its centre on the plane, and bad sweeps."""

import numpy as np
import pytest

from handretarget.errors import InvalidInput
from handretarget.human.exoskeleton.arc_fit import fit_arc, fit_plane, fit_sphere_on_plane

CENTRE, RADIUS = np.array([0.07, 0.012, -0.017]), 0.092


def arc(normal, span_deg: float = 90.0, n: int = 100, noise: float = 0.0, seed: int = 0) -> np.ndarray:
    """n points on a circle about CENTRE in the plane with ``normal``, over ``span_deg``."""
    normal = np.asarray(normal, dtype=np.float64) / np.linalg.norm(normal)
    u = np.cross(normal, [0.3, 0.5, 0.8])
    u /= np.linalg.norm(u)
    w = np.cross(normal, u)
    psi = np.radians(np.linspace(0.0, span_deg, n))
    p = CENTRE + RADIUS * (np.outer(np.cos(psi), u) + np.outer(np.sin(psi), w))
    return p + np.random.default_rng(seed).normal(0.0, noise, p.shape)


@pytest.mark.parametrize("tilt_deg", [90.0, 60.0, 30.0, 11.0, 9.0, 5.0, 1.0, 0.0])
def test_the_plane_is_found_as_it_sweeps_through_vertical(tilt_deg: float) -> None:
    """Normal tilted ``tilt_deg`` from horizontal: 90 is a horizontal plane (the z-form), 0 a vertical one,
    which z = a0 x + a1 y + a2 cannot hold (SVD)."""
    t = np.radians(tilt_deg)
    normal = np.array([np.cos(t), 0.0, np.sin(t)])
    fit = fit_arc(arc(normal))
    assert fit.plane.method == ("z-form" if tilt_deg > 10.0 else "svd")
    assert abs(abs(fit.plane.normal @ normal) - 1.0) < 1e-12
    np.testing.assert_allclose(fit.p_W_base, CENTRE, atol=1e-9)
    assert fit.length == pytest.approx(RADIUS, abs=1e-9)
    assert fit.span_deg == pytest.approx(90.0, abs=1e-6)


def test_the_z_form_is_the_least_squares_plane() -> None:
    p = arc([0.2, 0.3, 1.0], noise=0.001)
    plane = fit_plane(p)
    A = np.column_stack([p[:, 0], p[:, 1], np.ones(len(p))])
    (a0, a1, a2), *_ = np.linalg.lstsq(A, p[:, 2], rcond=None)
    n = np.array([a0, a1, -1.0]) / np.linalg.norm([a0, a1, -1.0])
    np.testing.assert_allclose(plane.normal, n, atol=1e-12)


def test_the_sphere_centre_lies_on_the_plane_and_meets_the_printed_constraint() -> None:
    p = arc([0.2, 0.3, 1.0], noise=0.0008)
    plane = fit_plane(p)
    centre, radius, _ = fit_sphere_on_plane(p, plane)
    assert plane.normal @ centre == pytest.approx(plane.offset, abs=1e-12)
    a0, a1 = -plane.normal[:2] / plane.normal[2]  # back to z = a0 x + a1 y + a2
    a2 = plane.offset / plane.normal[2]
    a, b, c = -2.0 * centre
    assert a0 * a + a1 * b - c - 2.0 * a2 == pytest.approx(0.0, abs=1e-12)
    # without the constraint an arc admits a whole family of spheres; with it, the circle's own centre
    assert np.linalg.norm(centre - CENTRE) < 0.002 and abs(radius - RADIUS) < 0.002


def test_noise_and_span_move_the_fit_as_expected() -> None:
    errors = {s: np.linalg.norm(fit_arc(arc([0, 0, 1], span_deg=s, noise=0.0005)).p_W_base - CENTRE)
              for s in (30.0, 90.0, 150.0)}  # fmt: skip
    assert errors[150.0] < errors[30.0] and errors[90.0] < 0.002
    fit = fit_arc(arc([0, 0, 1], noise=0.0005))
    assert 0.0003 < fit.residual_rms < 0.0008 and 0.0003 < fit.out_of_plane_rms < 0.0008


@pytest.mark.parametrize(
    ("points", "match"),
    [
        (np.zeros((3, 3)), "3 points; an arc needs at least 5"),
        (np.outer(np.linspace(0, 1, 10), [1.0, 2.0, 3.0]), "collinear"),
        (np.full((10, 3), 0.1), "collinear"),
        (np.vstack([arc([0, 0, 1])[:9], [[np.nan, 0.0, 0.0]]]), "1 point\\(s\\) hold NaN"),
        (np.zeros((10, 2)), r"expected \(N, 3\) positions or \(N, 4, 4\) poses"),
        ("abc", "not a numeric array"),
    ],
    ids=["too_few", "collinear", "one_point", "nan", "shape", "text"],
)
def test_bad_sweeps_get_a_clear_error(points, match: str) -> None:
    with pytest.raises(InvalidInput, match=match):
        fit_arc(points, "index")


def test_poses_give_their_positions() -> None:
    p = arc([0, 0, 1])
    T = np.tile(np.eye(4), (len(p), 1, 1))
    T[:, :3, 3] = p
    np.testing.assert_allclose(fit_arc(T).p_W_base, fit_arc(p).p_W_base)
