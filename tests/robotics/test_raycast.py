"""Numba ray caster: ground plane, triangles, nearest hit, edges, culling, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from robotics.sensors.raycast import RayMesh

pytestmark = pytest.mark.robotics

# a 1 m wide, 0.5 m high wall across x = 2 (two triangles), standing on the ground
WALL = np.array([[2.0, -0.5, 0.0], [2.0, 0.5, 0.0], [2.0, 0.5, 0.5], [2.0, -0.5, 0.5]])
WALL_TRIANGLES = np.array([0, 1, 2, 0, 2, 3])


@pytest.fixture(scope="module")
def wall() -> RayMesh:
    return RayMesh(WALL, WALL_TRIANGLES, cell=0.3)


def test_nearest_of_wall_and_ground(wall: RayMesh) -> None:
    start = np.array([0.0, 0.0, 0.3])
    ends = np.array(
        [
            [4.0, 0.0, 0.3],  # level: the wall at 2 m of 4 m
            [4.0, 0.0, -0.3],  # down: the ground at z = 0 (x = 2) ties with the wall's foot
            [1.0, 0.0, -0.3],  # steep: the ground at x = 0.5 before the wall
            [4.0, 2.0, 0.3],  # beside the wall, level: nothing
            [4.0, 0.0, 1.3],  # over the wall: nothing
            [-4.0, 0.0, 0.3],  # backwards: nothing
        ]
    )
    fraction, hit = wall.cast(start, ends)
    assert hit.tolist() == [True, True, True, False, False, False]
    np.testing.assert_allclose(fraction, [0.5, 0.5, 0.5, 1.0, 1.0, 1.0], rtol=0, atol=1e-12)


def test_back_face_and_start_below_ground(wall: RayMesh) -> None:
    fraction, hit = wall.cast(np.array([3.0, 0.0, 0.25]), np.array([[1.0, 0.0, 0.25]]))
    assert hit[0] and fraction[0] == pytest.approx(0.5)  # both faces count, as in Bullet
    fraction, hit = wall.cast(np.array([0.0, 0.0, -1.0]), np.array([[0.0, 0.0, 1.0]]))
    assert hit[0] and fraction[0] == pytest.approx(0.5)  # the plane is hit from below too


def test_ground_off_and_rays_outside_the_grid() -> None:
    mesh = RayMesh(WALL, WALL_TRIANGLES, ground=False)
    far = np.array([[50.0, 50.0, -1.0], [2.0, 0.0, -1.0]])
    fraction, hit = mesh.cast(np.array([40.0, 40.0, 1.0]), far)
    assert not hit[0] and fraction[0] == 1.0
    fraction, hit = mesh.cast(np.array([2.0, 0.0, 1.0]), far[1:])
    assert not hit[0]  # runs down the wall's plane, never crossing it


def test_edge_slack_matches_bullet(wall: RayMesh) -> None:
    """Level rays around the wall's top edge: hit where PyBullet hits, to rounding.

    Bullet accepts crossings up to 5e-5 m outside this edge, but also culls rays by its BVH's
    quantised boxes, which here cut the slack at about 4e-5 m; the sweep leaves out the band
    between (on the study's curb meshes no ray of 2.3 M differed).
    """
    p = pytest.importorskip("pybullet")
    client = p.connect(p.DIRECT)
    try:
        shape = p.createCollisionShape(
            p.GEOM_MESH,
            vertices=WALL.tolist(),
            indices=WALL_TRIANGLES.tolist(),
            flags=p.GEOM_FORCE_CONCAVE_TRIMESH,
            physicsClientId=client,
        )
        p.createMultiBody(0.0, shape, physicsClientId=client)
        p.createMultiBody(0.0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=client))
        heights = 0.5 + np.concatenate([np.linspace(-2e-4, 3e-5, 60), np.linspace(1e-4, 2e-4, 21)])
        start, ends = np.zeros((81, 3)), np.zeros((81, 3))
        start[:, 2] = ends[:, 2] = heights
        ends[:, 0], ends[:, 1] = 4.0, 0.3
        res = p.rayTestBatch(start.tolist(), ends.tolist(), physicsClientId=client)
    finally:
        p.disconnect(client)
    bullet_hit = np.array([r[0] >= 0 for r in res])
    bullet_fraction = np.array([r[2] if r[0] >= 0 else 1.0 for r in res])
    hit = np.zeros(81, dtype=bool)
    fraction = np.ones(81)
    for k in range(81):  # one start point per cast
        fraction[k : k + 1], hit[k : k + 1] = wall.cast(start[k], ends[k : k + 1])
    assert bullet_hit.any() and not bullet_hit.all()  # the slack edge lies inside the sweep
    assert heights[bullet_hit].max() > 0.5  # Bullet accepts crossings just above the edge
    np.testing.assert_array_equal(hit, bullet_hit)
    np.testing.assert_allclose(fraction, bullet_fraction, rtol=0, atol=1e-12)


def test_many_cells_and_long_rays_agree_with_brute_force() -> None:
    rng = np.random.default_rng(0)
    verts = rng.uniform([-3, -3, 0], [3, 3, 0.4], size=(300, 3))
    tris = rng.integers(0, 300, size=3 * 200)
    binned = RayMesh(verts, tris, cell=0.2)
    single = RayMesh(verts, tris, cell=100.0)  # one cell: every triangle is tested
    start = np.array([0.1, -0.2, 0.6])
    ends = start + rng.normal(size=(2000, 3)) * 4
    f_binned, h_binned = binned.cast(start, ends)
    f_single, h_single = single.cast(start, ends)
    np.testing.assert_array_equal(h_binned, h_single)
    np.testing.assert_array_equal(f_binned, f_single)
    assert (h_binned & (f_binned < (0.6 / (0.6 - ends[:, 2])))).sum() > 200  # mesh hits


@pytest.mark.parametrize(
    ("args", "kwargs", "message"),
    [
        ((np.zeros((2, 2)), [0, 1, 1]), {}, r"vertices must have shape \(V, 3\)"),
        ((WALL, [0, 1]), {}, r"indices must be a non-empty multiple of 3 in \[0, 3\]"),
        ((WALL, [0, 1, 4]), {}, r"indices must be a non-empty multiple of 3 in \[0, 3\]"),
        ((WALL, WALL_TRIANGLES), {"cell": 0.0}, r"cell must be a positive length in m, got 0.0"),
    ],
)
def test_bad_mesh(args, kwargs, message) -> None:
    with pytest.raises(ValueError, match=message):
        RayMesh(*args, **kwargs)


def test_bad_rays(wall: RayMesh) -> None:
    with pytest.raises(ValueError, match=r"ends must have shape \(N, 3\), got \(3,\)"):
        wall.cast(np.zeros(3), np.ones(3))
    with pytest.raises(ValueError, match=r"ray start and end points must be finite"):
        wall.cast(np.zeros(3), np.array([[np.nan, 0.0, 0.0]]))
