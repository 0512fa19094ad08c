"""The tissue's render surface: one watertight MuJoCo skin over the shell and the wall around it.

Why a skin: the flex's own faces and a separate wall mesh met at the shell's border with
different vertex spacings (T-junctions) and the border faces moved with the flex, so the
dark background showed through as black pixels and dashes along that seam. A skin is one
mesh with shared vertices (no T-junctions, no gaps at any size), updated by MuJoCo each frame.

Layout (in the tissue body's frame, +z the outward normal): the shell part is a grid over the
shell's graded axis (`graded_axis_m`: the grid layout's lines, the rings layout's fine block
and ring half widths), each axis cell split so skin cells are at most `detail_cell_m` within
`detail_half_width_m` of the centre and `coarse_subdivisions` per cell beyond. A skin vertex
moves with the shell: its displacement is the Catmull-Rom (cubic, C1) or bilinear
interpolation, in grid index space, of the displacements at the axis grid's nodes, and each
node's displacement is the shell's (piecewise linear) at that point: the shell vertex itself
where one sits there (every node of the grid layout, the rings layout's fine block), else
barycentric in the shell triangle holding it. All of it is linear in the shell vertices'
displacements, so it is written as skin bone weights (MuJoCo allows the negative weights of
cubic interpolation). Pinned shell vertices and the wall are bound to the tissue body.
The wall is a grid whose cells grow outwards from `surround_cell_m`, joined to the shell's
border by a zipper strip of triangles that share both sides' vertices. The skin is inflated
by the flex radius, so it lies on the flex's contact surface, as the flex's faces did.

Bind poses are given in the tissue body's frame; since the shell's vertex bodies only slide
(no rotation), the skin is correct wherever the tissue body sits.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import mujoco
import numpy as np

from robot.errors import InvalidSimOption
from robot.sim.look import TissueLook
from robot.sim.tissue import TissueConfig, graded_axis_m, shell_mesh, texcoord_of

__all__ = ["SkinBone", "SkinLayout", "add_tissue_skin", "skin_layout"]


class SkinBone(NamedTuple):
    """The skin vertices one shell vertex (or the static tissue body, `shell_vertex` -1) moves."""

    shell_vertex: int
    vertex_ids: np.ndarray
    weights: np.ndarray


class SkinLayout(NamedTuple):
    """The skin's rest geometry in the tissue body's frame [m] and its bone weights."""

    vertices_m: np.ndarray
    """(N, 3) rest positions on the mid-surface (z = 0)."""
    faces: np.ndarray
    """(M, 3) vertex ids, counter-clockwise seen from +z."""
    texcoord: np.ndarray
    """(N, 2) texture coordinates (the shell's mapping, `texcoord_of`)."""
    bones: list[SkinBone]
    n_shell_side: int
    """Skin vertices along one side of the shell part (its grid is n x n, ids first)."""


def _shell_params(cfg: TissueConfig, look: TissueLook) -> np.ndarray:
    """Grid-index coordinates of the skin's shell vertices along one axis."""
    x = graded_axis_m(cfg)
    params: list[float] = []
    for k in range(len(x) - 1):
        s = look.coarse_subdivisions
        if max(abs(x[k]), abs(x[k + 1])) <= look.detail_half_width_m + 1e-9:
            s = max(s, math.ceil((x[k + 1] - x[k]) / look.detail_cell_m - 1e-9))
        params += [k + t / s for t in range(s)]
    params.append(len(x) - 1.0)
    return np.array(params)


def _node_weights(cfg: TissueConfig, x: np.ndarray) -> np.ndarray:
    """B[g, v]: the shell's displacement at axis-grid node g = i * n + j (point (x_i, x_j)) as
    a combination of shell vertex v's, barycentric in the shell triangle holding the node."""
    mesh = shell_mesh(cfg)
    n = len(x)
    gx, gy = np.meshgrid(x, x, indexing="ij")
    nodes = np.column_stack([gx.ravel(), gy.ravel()])
    tri = mesh.points_m[mesh.elements]  # (M, 3, 2)
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    B = np.zeros((n * n, len(mesh.points_m)))
    for g, p in enumerate(nodes):
        l1 = ((p[0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (p[1] - a[:, 1]) * (c[:, 0] - a[:, 0])) / det
        l2 = ((b[:, 0] - a[:, 0]) * (p[1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (p[0] - a[:, 0])) / det
        bary = np.stack([1.0 - l1 - l2, l1, l2], axis=1)
        inside = np.flatnonzero(bary.min(axis=1) >= -1e-9)
        if not len(inside):
            raise InvalidSimOption("shell mesh", cfg.mesh, "a mesh covering its square patch")
        t = inside[0]
        for vertex, w in zip(mesh.elements[t], np.clip(bary[t], 0.0, 1.0), strict=True):
            if w > 1e-12:
                B[g, vertex] += w
    return B / B.sum(axis=1, keepdims=True)


def _stencil(p: float, x: np.ndarray, cubic: bool) -> list[tuple[int, float]]:
    """(axis node, weight) pairs interpolating at grid coordinate p (nodes may be outside).

    Cubic: the non-uniform Catmull-Rom (cubic Hermite) spline of the axis positions `x`,
    tangents (p[i+1] - p[i-1]) / (x[i+1] - x[i-1]), C1 in space however the cells grade; a
    node beyond the ends sits one cell further out (its value is the static tissue's)."""
    n = len(x)
    i0 = min(int(np.floor(p)), n - 2)
    s = p - i0
    if not cubic:
        return [(i0, 1.0 - s), (i0 + 1, s)]

    def at(k: int) -> float:
        if k < 0:
            return 2 * x[0] - x[1]
        if k >= n:
            return 2 * x[-1] - x[-2]
        return float(x[k])

    h = at(i0 + 1) - at(i0)
    s2, s3 = s * s, s * s * s
    h00, h10 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s
    h01, h11 = -2 * s3 + 3 * s2, s3 - s2
    a = h10 * h / (at(i0 + 1) - at(i0 - 1))  # weight of the tangent at i0
    b = h11 * h / (at(i0 + 2) - at(i0))  # weight of the tangent at i0 + 1
    return [(i0 - 1, -a), (i0, h00 - b), (i0 + 1, h01 + a), (i0 + 2, b)]


def _grid_faces(ids: np.ndarray, cells: np.ndarray) -> list[tuple[int, int, int]]:
    """Two counter-clockwise triangles per selected cell of an id grid [i along x, j along y]."""
    i, j = np.nonzero(cells)
    v00, v10, v11, v01 = ids[i, j], ids[i + 1, j], ids[i + 1, j + 1], ids[i, j + 1]
    tris = np.concatenate([np.stack([v00, v10, v11], 1), np.stack([v00, v11, v01], 1)])
    return [tuple(t) for t in tris.tolist()]


def _surround_axis(a: float, b: float, look: TissueLook) -> np.ndarray:
    """Positions from a to b [m]: the first cell `surround_cell_m`, then growing."""
    widths = [look.surround_cell_m]
    while sum(widths) < b - a - 1e-12:
        widths.append(widths[-1] * look.surround_growth)
    w = np.array(widths)
    if len(w) > 1:  # keep the first cell, stretch the others to end exactly at b
        w[1:] *= (b - a - w[0]) / w[1:].sum()
    else:
        w[0] = b - a
    return a + np.concatenate([[0.0], np.cumsum(w)])


def _square_loop(ids_grid: np.ndarray) -> np.ndarray:
    """Border of a square id grid [i along x, j along y], counter-clockwise from (-, -)."""
    bottom = ids_grid[:, 0]
    right = ids_grid[-1, 1:]
    top = ids_grid[-2::-1, -1]
    left = ids_grid[0, -2:0:-1]
    return np.concatenate([bottom, right, top, left])


def _perimeter_param(xy: np.ndarray) -> np.ndarray:
    """Cumulative perimeter fraction of a closed loop's vertices, 0 at the first, and 1 (closed)."""
    seg = np.linalg.norm(np.diff(np.vstack([xy, xy[:1]]), axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(seg)]) / seg.sum()


def _zipper(inner: np.ndarray, outer: np.ndarray, xy: np.ndarray) -> list[tuple[int, int, int]]:
    """Triangles joining two closed counter-clockwise loops (vertex ids) that start at matching
    corners: each triangle shares an edge of one loop and a vertex of the other."""
    tp, tq = _perimeter_param(xy[inner]), _perimeter_param(xy[outer])
    n_p, n_q = len(inner), len(outer)
    i = j = 0
    tris = []
    while i < n_p or j < n_q:
        p0, q0 = inner[i % n_p], outer[j % n_q]
        if j == n_q or (i < n_p and tp[i + 1] <= tq[j + 1]):
            tris.append((p0, q0, inner[(i + 1) % n_p]))
            i += 1
        else:
            tris.append((p0, q0, outer[(j + 1) % n_q]))
            j += 1
    return tris


def skin_layout(
    cfg: TissueConfig,
    look: TissueLook,
    is_free: Callable[[int], bool],
    surround_half_width_m: float = 0.0,
) -> SkinLayout:
    """The skin over the shell (`is_free(v)`: shell vertex v has its own body, i.e. is not
    pinned) and, when `surround_half_width_m` > the shell's half width, the wall out to it."""
    a = cfg.half_width_m
    if surround_half_width_m and not a + look.surround_cell_m < surround_half_width_m <= 0.5:
        raise InvalidSimOption(
            "surround_half_width_m",
            surround_half_width_m,
            f"0 (none) or in ({a + look.surround_cell_m:.4g}, 0.5] m",
        )
    x = graded_axis_m(cfg)
    n = len(x)
    params = _shell_params(cfg, look)
    axis = np.interp(params, np.arange(n), x)
    ns = len(axis)
    gx, gy = np.meshgrid(axis, axis, indexing="ij")
    xy = [np.column_stack([gx.ravel(), gy.ravel()])]
    shell_ids = np.arange(ns * ns).reshape(ns, ns)
    faces: list[tuple[int, int, int]] = _grid_faces(shell_ids, np.ones((ns - 1, ns - 1), bool))

    # Bone weights of the shell part, per axis first: W[k, i] = weight of axis node i at skin
    # index k (stencil entries outside the grid dropped). A skin vertex's weight on node
    # (i, j) is W[row, i] W[col, j], and on shell vertex v the sum of those over the nodes
    # times B[node, v]; what the free vertices do not carry goes to the tissue body (static),
    # so the pinned border and everything outside stays put.
    cubic = look.interpolation == "cubic"
    W = np.zeros((ns, n))
    for k, p in enumerate(params):
        for i, w in _stencil(p, x, cubic):
            if 0 <= i < n:
                W[k, i] += w
    B = _node_weights(cfg, x)
    acc: dict[int, tuple[list[int], list[float]]] = {}
    carried = np.zeros(ns * ns)
    for v in range(B.shape[1]):
        if not is_free(v):
            continue
        field = np.zeros((ns, ns))
        for g in np.flatnonzero(B[:, v]):
            i, j = divmod(int(g), n)
            field += B[g, v] * np.outer(W[:, i], W[:, j])
        ids = np.flatnonzero(np.abs(field.ravel()) > 1e-12)
        if not len(ids):
            continue
        w = field.ravel()[ids]
        acc[v] = (ids.tolist(), w.tolist())
        carried[ids] += w
    rest = 1.0 - carried
    static = np.flatnonzero(np.abs(rest) > 1e-12)
    acc[-1] = (static.tolist(), rest[static].tolist())

    n_static_start = ns * ns
    static_ids: list[int] = []
    if surround_half_width_m:
        a1 = a + look.surround_cell_m
        side = _surround_axis(a1, surround_half_width_m, look)
        k_inner = max(2, round(2 * a1 / look.surround_cell_m))
        inner = np.linspace(-a1, a1, k_inner + 1)
        saxis = np.concatenate([-side[::-1], inner[1:-1], side])
        nq = len(saxis)
        ids = np.full((nq, nq), -1)
        lo, hi = len(side) - 1, nq - len(side)  # grid indices of -a1 and +a1
        keep = np.ones((nq, nq), bool)
        keep[lo + 1 : hi, lo + 1 : hi] = False  # strictly inside the hole: no vertex
        sx, sy = np.meshgrid(saxis, saxis, indexing="ij")
        ids[keep] = n_static_start + np.arange(keep.sum())
        xy.append(np.column_stack([sx[keep], sy[keep]]))
        static_ids = list(range(n_static_start, n_static_start + int(keep.sum())))
        cells = np.ones((nq - 1, nq - 1), bool)
        cells[lo:hi, lo:hi] = False  # the hole the shell and the zipper fill
        faces += _grid_faces(ids, cells)
        all_xy = np.vstack(xy)
        faces += _zipper(
            _square_loop(shell_ids), _square_loop(ids[lo : hi + 1, lo : hi + 1]), all_xy
        )
    else:
        all_xy = xy[0]
    if static_ids:
        acc[-1][0].extend(static_ids)
        acc[-1][1].extend([1.0] * len(static_ids))
    face_arr = np.array(faces, dtype=np.int64)
    # Every face counter-clockwise seen from +z (the skin is one-sided: it faces the lens).
    p = all_xy[face_arr]
    cross = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 1, 1] - p[:, 0, 1]) * (
        p[:, 2, 0] - p[:, 0, 0]
    )
    flip = cross < 0
    face_arr[flip] = face_arr[flip][:, [0, 2, 1]]
    verts = np.column_stack([all_xy, np.zeros(len(all_xy))])
    bones = [
        SkinBone(k, np.array(v, dtype=np.int64), np.array(w, dtype=float))
        for k, (v, w) in sorted(acc.items())
    ]
    return SkinLayout(verts, face_arr, texcoord_of(cfg, all_xy), bones, ns)


def add_tissue_skin(
    spec: mujoco.MjSpec,
    cfg: TissueConfig,
    look: TissueLook,
    *,
    name: str,
    material: str,
    surround_half_width_m: float = 0.0,
) -> SkinLayout:
    """Add the skin `name`_skin over the shell of body `name` (built by `tissue_spec`)."""

    def is_free(v: int) -> bool:
        return spec.body(f"{name}_{v}") is not None

    layout = skin_layout(cfg, look, is_free, surround_half_width_m)
    points = shell_mesh(cfg).points_m
    skin = spec.add_skin(name=f"{name}_skin")
    skin.vert = layout.vertices_m.ravel().tolist()
    skin.face = layout.faces.ravel().tolist()
    skin.texcoord = layout.texcoord.ravel().tolist()
    skin.inflate = cfg.radius_m
    skin.material = material
    bodyname, bindpos, bindquat = [], [], []
    for bone in layout.bones:
        if bone.shell_vertex < 0:
            bodyname.append(name)
            bindpos += [0.0, 0.0, 0.0]
        else:
            bodyname.append(f"{name}_{bone.shell_vertex}")
            bindpos += [*(float(c) for c in points[bone.shell_vertex]), 0.0]
        bindquat += [1.0, 0.0, 0.0, 0.0]
    skin.bodyname = bodyname
    skin.bindpos = bindpos
    skin.bindquat = bindquat
    skin.vertid = [b.vertex_ids.tolist() for b in layout.bones]
    skin.vertweight = [b.weights.tolist() for b in layout.bones]
    return layout
