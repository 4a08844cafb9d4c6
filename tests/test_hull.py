import numpy as np
import pytest
from hypothesis import given, strategies as st

from hrsf_drake import hull


def test_cuboid_from_spheres_and_distance():
    box = hull.cuboid_from_spheres([[0, 0, 0], [1, 2, 3]], [0.1, 0.2], margin=0.05)
    np.testing.assert_allclose(box, [-0.15, 1.25, -0.15, 2.25, -0.15, 3.25])
    d = hull.distance_to_cuboid([[0.5, 1, 1], [2.25, 1, 1], [2.25, 3.25, 1]], box)
    np.testing.assert_allclose(d, [0, 1.0, np.hypot(1.0, 1.0)])


def test_closest_to_cuboid_breaks_ties_by_the_centre():
    box = np.array([0, 2, 0, 2, 0, 2.0])
    assert hull.closest_to_cuboid([[3, 1, 1], [0.1, 0.1, 0.1], [1.1, 1, 1]], box) == 2
    assert hull.closest_to_cuboid([[5, 1, 1], [2.5, 1, 1]], box) == 1
    with pytest.raises(ValueError):
        hull.closest_to_cuboid(np.zeros((0, 3)), box)


def test_bad_cuboids_are_rejected():
    with pytest.raises(ValueError, match="ordered"):
        hull.distance_to_cuboid([[0, 0, 0]], [1, 0, 0, 1, 0, 1])
    with pytest.raises(ValueError, match="6 finite"):
        hull.distance_to_cuboid([[0, 0, 0]], [0, 1, 0, 1, 0, np.nan])


def test_distance_to_capsules():
    d = hull.distance_to_capsules([[0, 0, 2], [0.5, 0, 0], [3, 0, 0]],
                                  p_A=[[0, 0, 0]], p_B=[[0, 0, 1]], radii=[0.1])
    np.testing.assert_allclose(d, [0.9, 0.4, 2.9])


@given(st.lists(st.floats(-3, 3), min_size=3, max_size=3))
def test_capsule_hull_is_never_further_than_the_cuboid_hull(p):
    """The cuboid encloses the capsules, so a point is at least as close to the cuboid."""
    a, b, r = np.array([[0, 0, 0], [0, 0, 1.0]]), np.array([[0, 0, 1.0], [0.5, 0, 1.0]]), np.array(
        [0.1, 0.05])
    box = hull.cuboid_from_spheres(np.vstack([a, b]), np.concatenate([r, r]))
    assert hull.distance_to_cuboid([p], box)[0] <= hull.distance_to_capsules([p], a, b, r)[0] + 1e-12


def test_point_speeds_bound_every_surface_point_and_match_the_numpy_formula():
    from hrsf_drake.robot_geometry import RobotSpheres
    rng = np.random.default_rng(0)
    n, k = 4, 12
    spheres = RobotSpheres(tuple(range(n)), tuple("abcd"), rng.integers(0, n, k),
                           rng.normal(size=(k, 3)), rng.random(k))
    for _ in range(20):
        R = np.array([np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(n)])
        p, w, v = (rng.normal(size=(n, 3)) for _ in range(3))
        speeds = spheres.point_speeds(R, p, w, v)
        # The written-out arithmetic is np.cross's and np.linalg.norm's, bit for bit.
        r = np.einsum("kij,kj->ki", R[spheres.sphere_body], spheres.p_BC)
        ww = w[spheres.sphere_body]
        centre = v[spheres.sphere_body] + np.cross(ww, r)
        np.testing.assert_array_equal(
            speeds, np.linalg.norm(centre, axis=1) + np.linalg.norm(ww, axis=1) * spheres.radii)
        # Every point of each sphere moves no faster than its bound.
        u = rng.normal(size=(k, 3))
        points = r + u / np.linalg.norm(u, axis=1, keepdims=True) * spheres.radii[:, None]
        point_speed = np.linalg.norm(v[spheres.sphere_body] + np.cross(ww, points), axis=1)
        assert np.all(point_speed <= speeds + 1e-12)
