"""Triangle meshes of the tissue shell, in its plane (local x, y [m]; the fine zone's centre at 0).

Two layouts share one graded axis (`graded_axis_m`: a uniform fine zone, then cells growing
geometrically out to the pinned border):

- ``grid``: the tensor grid of that axis (every x with every y; two triangles per quad). The
  fine zone's lines run on through the coarse cells out to the border, so most vertices of a
  15 x 15 grid sit where nothing touches the shell.
- ``rings``: the fine zone as a uniform block, then square rings at the axis' outer
  coordinates, each with as many vertices as the block's boundary (4 x its cells per side);
  quads between rings are split along their shorter diagonal. Same fine zone and radial
  grading with far fewer vertices: 5 x 5 + 3 rings of 16 = 73 (57 free) vs 15 x 15 (169 free).

Each vertex carries an area [m^2] for its foundation spring: the grid keeps the product of its
two tributary lengths (half of each adjacent cell per axis); the rings lump a third of each
adjacent triangle. Both tile the patch exactly.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = [
    "MESH_LAYOUTS",
    "ShellMesh",
    "graded_axis",
    "grid_mesh",
    "rings_mesh",
    "tributary_lengths",
]

MESH_LAYOUTS: tuple[str, ...] = ("rings", "grid")
"""Shell layouts `TissueConfig.mesh` accepts."""


class ShellMesh(NamedTuple):
    """A shell's vertices and triangles in its plane."""

    points_m: np.ndarray
    """Vertex positions (N, 2) [m]."""
    elements: np.ndarray
    """Triangles (M, 3), vertex ids, counter-clockwise seen from +z."""
    pinned: np.ndarray
    """Ids of the border vertices (pinned to the shell's body)."""
    area_m2: np.ndarray
    """Area each vertex carries (N,) [m^2] (the border's too: the areas tile the patch)."""
    centre: int
    """Id of the vertex nearest the fine zone's centre."""


def graded_axis(
    half_width_m: float,
    fine_half_width_m: float,
    fine_cell_m: float,
    coarse_cells: int,
    growth: float,
) -> np.ndarray:
    """Vertex coordinates along one axis [m]: uniform fine zone, then `coarse_cells` cells per
    side growing by `growth` to +-half_width_m (none: the fine zone is the whole patch)."""
    n_fine = round(2 * fine_half_width_m / fine_cell_m)
    fine = np.linspace(-fine_half_width_m, fine_half_width_m, n_fine + 1)
    if coarse_cells == 0:
        return fine
    widths = growth ** np.arange(1, coarse_cells + 1)
    widths *= (half_width_m - fine_half_width_m) / widths.sum()
    outer = fine_half_width_m + np.cumsum(widths)
    outer[-1] = half_width_m
    return np.concatenate([-outer[::-1], fine, outer])


def tributary_lengths(x: np.ndarray) -> np.ndarray:
    """Length of the axis each vertex covers (half of each adjacent cell) [m]."""
    length = np.empty_like(x)
    length[1:-1] = (x[2:] - x[:-2]) / 2
    length[0], length[-1] = (x[1] - x[0]) / 2, (x[-1] - x[-2]) / 2
    return length


def _lumped_areas(points: np.ndarray, elements: np.ndarray) -> np.ndarray:
    """A third of each triangle's area to each of its vertices [m^2]."""
    p = points[elements]  # (M, 3, 2)
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    tri = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    area = np.zeros(len(points))
    np.add.at(area, elements.ravel(), np.repeat(tri / 3, 3))
    return area


def grid_mesh(x: np.ndarray) -> ShellMesh:
    """The tensor grid of axis `x` (vertex id = i * n + j, i along x), border pinned."""
    n = len(x)
    gx, gy = np.meshgrid(x, x, indexing="ij")
    points = np.stack([gx.ravel(), gy.ravel()], axis=1)
    elements = []
    for i in range(n - 1):
        for j in range(n - 1):
            a, b, c, d = i * n + j, (i + 1) * n + j, (i + 1) * n + j + 1, i * n + j + 1
            elements += [a, b, c, a, c, d]
    border = [i * n + j for i in range(n) for j in range(n) if i in (0, n - 1) or j in (0, n - 1)]
    length = tributary_lengths(x)
    area = np.outer(length, length).ravel()
    centre = int(np.argmin(np.abs(x))) * (n + 1)
    return ShellMesh(points, np.array(elements).reshape(-1, 3), np.array(border), area, centre)


def rings_mesh(x: np.ndarray, n_fine: int) -> ShellMesh:
    """The fine block of axis `x` (its middle `n_fine` cells), then one square ring per outer
    coordinate of `x` with 4 * n_fine vertices; the last ring is the pinned border."""
    n_coarse = (len(x) - n_fine - 1) // 2
    fine = x[n_coarse : n_coarse + n_fine + 1]
    rings = x[n_coarse + n_fine + 1 :]
    m = n_fine + 1
    gx, gy = np.meshgrid(fine, fine, indexing="ij")
    points = [np.stack([gx.ravel(), gy.ravel()], axis=1)]
    elements = []
    for i in range(n_fine):
        for j in range(n_fine):
            a, b, c, d = i * m + j, (i + 1) * m + j, (i + 1) * m + j + 1, i * m + j + 1
            elements += [a, b, c, a, c, d]
    # The block's boundary counter-clockwise, and its position on the unit square [-1, 1]^2.
    loop = (
        [(i, 0) for i in range(n_fine)]
        + [(n_fine, j) for j in range(n_fine)]
        + [(i, n_fine) for i in range(n_fine, 0, -1)]
        + [(0, j) for j in range(n_fine, 0, -1)]
    )
    unit = np.array([(2 * i / n_fine - 1, 2 * j / n_fine - 1) for i, j in loop])
    inner = np.array([i * m + j for i, j in loop])
    n_pts = m * m
    all_pts = points[0]
    for half in rings:
        ring = unit * half
        outer = n_pts + np.arange(len(unit))
        all_pts = np.concatenate([all_pts, ring])
        n_pts += len(unit)
        for k in range(len(unit)):
            p, q = inner[k], inner[(k + 1) % len(unit)]
            r, s = outer[(k + 1) % len(unit)], outer[k]
            # (p, s, r, q) runs counter-clockwise: inner -> outer -> next outer -> next inner.
            if np.linalg.norm(all_pts[p] - all_pts[r]) <= np.linalg.norm(all_pts[q] - all_pts[s]):
                elements += [p, s, r, p, r, q]
            else:
                elements += [p, s, q, s, r, q]
        inner = outer
    tris = np.array(elements).reshape(-1, 3)
    centre = int(np.argmin(np.linalg.norm(all_pts, axis=1)))
    return ShellMesh(all_pts, tris, inner.copy(), _lumped_areas(all_pts, tris), centre)
