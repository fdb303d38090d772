"""Ray casting against a static scene of the study: the ground plane z = 0 and one triangle mesh.

The LiDAR casts a few thousand rays per 50 ms step into a world whose only ray targets are
static: the ground and the curb mesh (the robot is masked out). PyBullet's ``rayTestBatch``
spends about 0.7 µs per ray on its command buffer and Python result tuples alone, more than
the geometry; this module casts the same rays in one Numba kernel over flat arrays.

The geometry follows Bullet's triangle ray test, so both agree to rounding: a triangle with
unnormalised normal ``n`` is hit when the ray's end points lie strictly on opposite sides of
its plane, at the fraction ``d_from / (d_from - d_to)`` of the ray, and the crossing point is
inside all three edges up to Bullet's tolerance of ``-1e-4 |n|²``; both faces count. The
nearest hit (smallest fraction) wins. Triangles are binned into a uniform xy grid; a ray only
visits the cells its segment crosses while it is within the mesh's height range.

Examples
--------
>>> import numpy as np
>>> verts = np.array([[1.0, -1, 0], [1, 1, 0], [1, 0, 1]])  # a wall at x = 1
>>> mesh = RayMesh(verts, np.array([0, 1, 2]))
>>> frac, hit = mesh.cast(np.array([0.0, 0, 0.5]), np.array([[5.0, 0, 0.5]]))
>>> float(frac[0]), bool(hit[0])
(0.2, True)
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["RayMesh"]

_EDGE_TOLERANCE = 1e-4  # Bullet's edge slack, relative to |n|² of the triangle's normal
# Bullet's edge slack lets a hit lie a few µm outside a triangle; both culling margins below
# are far wider, so they only decide which triangles are tested, never a result
_BIN_MARGIN = 1e-3  # m, triangles are binned into every cell their padded xy box touches
_Z_MARGIN = 1e-3  # m, slack of the height interval in which a ray can meet the mesh


class RayMesh:
    """The ground plane z = 0 plus a static triangle mesh, ready for batched ray casts.

    Parameters
    ----------
    vertices : ndarray, shape (V, 3)
        Mesh vertices in world coordinates (m).
    indices : ndarray of int, shape (3T,)
        Triangle vertex indices.
    cell : float
        Side of the xy grid cells that bin the triangles (m).
    ground : bool
        Whether rays also hit the ground plane z = 0.
    """

    def __init__(
        self,
        vertices: NDArray[np.floating],
        indices: NDArray[np.integer],
        *,
        cell: float = 0.25,
        ground: bool = True,
    ) -> None:
        verts = np.asarray(vertices, dtype=np.float64)
        idx = np.asarray(indices, dtype=np.int64).reshape(-1)
        if verts.ndim != 2 or verts.shape[1] != 3 or len(verts) == 0:
            raise ValueError(f"vertices must have shape (V, 3) with V >= 1, got {verts.shape}")
        if len(idx) == 0 or len(idx) % 3 or idx.min() < 0 or idx.max() >= len(verts):
            raise ValueError(
                f"indices must be a non-empty multiple of 3 in [0, {len(verts) - 1}], got "
                f"{len(idx)} values in [{idx.min() if len(idx) else '-'}, "
                f"{idx.max() if len(idx) else '-'}]"
            )
        if not (math.isfinite(cell) and cell > 0):
            raise ValueError(f"cell must be a positive length in m, got {cell!r}")
        tri = verts[idx.reshape(-1, 3)]  # (T, 3 corners, 3)
        self.v0 = np.ascontiguousarray(tri[:, 0])
        self.v1 = np.ascontiguousarray(tri[:, 1])
        self.v2 = np.ascontiguousarray(tri[:, 2])
        self.normal = np.cross(self.v1 - self.v0, self.v2 - self.v0)
        self.ground = bool(ground)
        self.z_range = (float(verts[:, 2].min()), float(verts[:, 2].max()))
        lo = tri[:, :, :2].min(axis=1) - _BIN_MARGIN
        hi = tri[:, :, :2].max(axis=1) + _BIN_MARGIN
        self.origin = lo.min(axis=0)
        self.cell = float(cell)
        shape = np.floor((hi.max(axis=0) - self.origin) / self.cell).astype(np.int64) + 1
        self.shape = (int(shape[0]), int(shape[1]))
        i_lo = np.floor((lo - self.origin) / self.cell).astype(np.int64)
        i_hi = np.minimum(np.floor((hi - self.origin) / self.cell).astype(np.int64), shape - 1)
        # every (triangle, cell) pair of each triangle's box of cells, triangles in order
        span = i_hi - i_lo + 1  # (T, 2) cells along x and y
        tri_of = np.repeat(np.arange(len(tri)), span[:, 0] * span[:, 1])
        first = np.concatenate([[0], np.cumsum(span[:, 0] * span[:, 1])[:-1]])
        k = np.arange(len(tri_of)) - first[tri_of]  # pair number within its triangle's box
        iy = i_lo[tri_of, 1] + k // span[tri_of, 0]
        ix = i_lo[tri_of, 0] + k % span[tri_of, 0]
        cell_of = ix * self.shape[1] + iy
        order = np.argsort(cell_of, kind="stable")
        self.cell_triangles = tri_of[order]
        counts = np.bincount(cell_of, minlength=self.shape[0] * self.shape[1])
        self.cell_start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)

    @property
    def n_triangles(self) -> int:
        """Triangles in the mesh."""
        return len(self.v0)

    def cast(
        self, start: NDArray[np.floating], ends: NDArray[np.floating]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Cast rays from one start point to many end points.

        Parameters
        ----------
        start : ndarray, shape (3,)
            Common start point of the rays (m).
        ends : ndarray, shape (N, 3)
            End points (m).

        Returns
        -------
        fraction : ndarray of float64, shape (N,)
            Fraction of the way from start to end of the nearest hit, 1.0 where none.
        hit : ndarray of bool, shape (N,)
            Whether the ray hit the ground or the mesh.
        """
        start = np.asarray(start, dtype=np.float64).reshape(3)
        ends = np.ascontiguousarray(ends, dtype=np.float64)
        if ends.ndim != 2 or ends.shape[1] != 3:
            raise ValueError(f"ends must have shape (N, 3), got {ends.shape}")
        if not (np.all(np.isfinite(start)) and np.all(np.isfinite(ends))):
            raise ValueError("ray start and end points must be finite")
        fraction = np.ones(len(ends))
        hit = np.zeros(len(ends), dtype=np.bool_)
        _cast_rays(
            start,
            ends,
            self.v0,
            self.v1,
            self.v2,
            self.normal,
            self.z_range[0],
            self.z_range[1],
            self.ground,
            self.origin[0],
            self.origin[1],
            self.cell,
            self.shape[0],
            self.shape[1],
            self.cell_start,
            self.cell_triangles,
            fraction,
            hit,
        )
        return fraction, hit


@njit(cache=True, inline="always")
def _triangle_fraction(
    v0: NDArray, v1: NDArray, v2: NDArray, n: NDArray, t: int, s: NDArray, e: NDArray, best: float
) -> float:
    """Fraction at which segment s→e crosses triangle t, or ``best`` if not nearer."""
    nx, ny, nz = n[t, 0], n[t, 1], n[t, 2]
    plane = nx * v0[t, 0] + ny * v0[t, 1] + nz * v0[t, 2]
    d_from = nx * s[0] + ny * s[1] + nz * s[2] - plane
    d_to = nx * e[0] + ny * e[1] + nz * e[2] - plane
    if d_from * d_to >= 0.0:
        return best
    f = d_from / (d_from - d_to)
    if f >= best:
        return best
    px = s[0] + (e[0] - s[0]) * f
    py = s[1] + (e[1] - s[1]) * f
    pz = s[2] + (e[2] - s[2]) * f
    tol = -_EDGE_TOLERANCE * (nx * nx + ny * ny + nz * nz)
    ax, ay, az = v0[t, 0] - px, v0[t, 1] - py, v0[t, 2] - pz
    bx, by, bz = v1[t, 0] - px, v1[t, 1] - py, v1[t, 2] - pz
    cx, cy, cz = v2[t, 0] - px, v2[t, 1] - py, v2[t, 2] - pz
    if (ay * bz - az * by) * nx + (az * bx - ax * bz) * ny + (ax * by - ay * bx) * nz < tol:
        return best
    if (by * cz - bz * cy) * nx + (bz * cx - bx * cz) * ny + (bx * cy - by * cx) * nz < tol:
        return best
    if (cy * az - cz * ay) * nx + (cz * ax - cx * az) * ny + (cx * ay - cy * ax) * nz < tol:
        return best
    return f


@njit(cache=True)
def _cast_rays(
    s: NDArray,
    ends: NDArray,
    v0: NDArray,
    v1: NDArray,
    v2: NDArray,
    normal: NDArray,
    z_lo: float,
    z_hi: float,
    ground: bool,
    gx: float,
    gy: float,
    cell: float,
    nx: int,
    ny: int,
    cell_start: NDArray,
    cell_triangles: NDArray,
    fraction: NDArray,
    hit: NDArray,
) -> None:
    """Nearest hit of each ray s→ends[i] with the plane z = 0 and the binned mesh."""
    for i in range(ends.shape[0]):
        e = ends[i]
        best = 1.0
        if ground and s[2] * e[2] < 0.0:
            best = s[2] / (s[2] - e[2])
            hit[i] = True
        # the part of the ray [f_in, f_out] within the mesh's height range
        dz = e[2] - s[2]
        if dz == 0.0:
            if s[2] < z_lo - _Z_MARGIN or s[2] > z_hi + _Z_MARGIN:
                fraction[i] = best
                continue
            f_in, f_out = 0.0, best
        else:
            fa = (z_lo - _Z_MARGIN - s[2]) / dz
            fb = (z_hi + _Z_MARGIN - s[2]) / dz
            f_in = max(0.0, min(fa, fb))
            f_out = min(best, max(fa, fb))
        if f_in > f_out:
            fraction[i] = best
            continue
        # clip the xy segment to the grid's box (Liang–Barsky), in ray fractions
        dx, dy = e[0] - s[0], e[1] - s[1]
        x_hi, y_hi = gx + nx * cell, gy + ny * cell
        for d, p0, lo, hi in ((dx, s[0], gx, x_hi), (dy, s[1], gy, y_hi)):
            if d == 0.0:
                if p0 < lo or p0 > hi:
                    f_in, f_out = 1.0, 0.0
            else:
                fa, fb = (lo - p0) / d, (hi - p0) / d
                f_in = max(f_in, min(fa, fb))
                f_out = min(f_out, max(fa, fb))
        if f_in > f_out:
            fraction[i] = best
            continue
        # walk the cells the segment crosses (Amanatides–Woo), in ray fractions
        x0, y0 = s[0] + dx * f_in, s[1] + dy * f_in
        ix = min(max(math.floor((x0 - gx) / cell), 0), nx - 1)
        iy = min(max(math.floor((y0 - gy) / cell), 0), ny - 1)
        step_x = 1 if dx > 0 else -1
        step_y = 1 if dy > 0 else -1
        if dx != 0.0:
            next_x = (gx + (ix + (1 if dx > 0 else 0)) * cell - s[0]) / dx
            delta_x = cell / abs(dx)
        else:
            next_x, delta_x = math.inf, math.inf
        if dy != 0.0:
            next_y = (gy + (iy + (1 if dy > 0 else 0)) * cell - s[1]) / dy
            delta_y = cell / abs(dy)
        else:
            next_y, delta_y = math.inf, math.inf
        while True:
            c = ix * ny + iy
            for k in range(cell_start[c], cell_start[c + 1]):
                f = _triangle_fraction(v0, v1, v2, normal, cell_triangles[k], s, e, best)
                if f < best:
                    best = f
                    hit[i] = True
            if min(next_x, next_y) > min(f_out, best):
                break
            if next_x < next_y:
                ix += step_x
                next_x += delta_x
            else:
                iy += step_y
                next_y += delta_y
            if ix < 0 or ix >= nx or iy < 0 or iy >= ny:
                break
        fraction[i] = best
