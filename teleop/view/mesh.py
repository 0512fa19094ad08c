"""The tissue surface as a triangle mesh: its faces (from the compiled flex, or the square grid
the shell is built as) and per-vertex normals."""

from __future__ import annotations

import math

import numpy as np

from teleop.view.errors import InvalidViewOption

__all__ = ["check_faces", "default_faces", "flex_faces", "grid_faces", "vertex_normals"]


def flex_faces(model: object, flex_id: int = 0) -> np.ndarray:
    """Triangles (m, 3) of a 2D flex of a compiled MuJoCo model, in the flex's own vertex
    numbering (the order of `flexvert_xpos` of that flex)."""
    m = model
    if not 0 <= flex_id < int(m.nflex):  # type: ignore[attr-defined]
        raise InvalidViewOption("flex_id", flex_id, f"in [0, {int(m.nflex) - 1}]")  # type: ignore[attr-defined]
    dim = int(m.flex_dim[flex_id])  # type: ignore[attr-defined]
    if dim != 2:
        raise InvalidViewOption("flex dim", dim, "2 (a shell)")
    start = int(m.flex_elemdataadr[flex_id])  # type: ignore[attr-defined]
    n = int(m.flex_elemnum[flex_id])  # type: ignore[attr-defined]
    return np.array(m.flex_elem[start : start + 3 * n], dtype=np.int32).reshape(n, 3)  # type: ignore[attr-defined]


def grid_faces(n_vertices: int) -> np.ndarray:
    """Triangles of a k x k vertex grid (vertex id = i * k + j), two per quad, in the order the
    shell is built (robot.sim.tissue): (a, b, c), (a, c, d) with b = a + k, d = a + 1."""
    k = math.isqrt(n_vertices)
    if k * k != n_vertices or k < 2:
        raise InvalidViewOption(
            "tissue vertex count", n_vertices, "a square grid (k*k, k >= 2) or pass the faces"
        )
    i, j = np.meshgrid(np.arange(k - 1), np.arange(k - 1), indexing="ij")
    a = (i * k + j).ravel()
    b, c, d = a + k, a + k + 1, a + 1
    return np.stack([a, b, c, a, c, d], axis=1).reshape(-1, 3).astype(np.int32)


def default_faces(n_vertices: int) -> np.ndarray:
    """Faces for a tissue of n_vertices when none were given: the default scene's shell
    (robot.sim.tissue.shell_mesh of SceneConfig().tissue, the flex's own triangles) if it has
    that many vertices, else a square grid's (`grid_faces`); raises InvalidViewOption."""
    from robot.sim.scene import SceneConfig
    from robot.sim.tissue import shell_mesh

    mesh = shell_mesh(SceneConfig().tissue)
    if len(mesh.points_m) == n_vertices:
        return np.asarray(mesh.elements, dtype=np.int32)
    return grid_faces(n_vertices)


def check_faces(faces: np.ndarray, n_vertices: int) -> np.ndarray:
    """faces as an int32 (m, 3) array indexing [0, n_vertices); raises InvalidViewOption."""
    f = np.asarray(faces)
    if f.ndim != 2 or f.shape[1] != 3 or len(f) == 0 or not np.issubdtype(f.dtype, np.integer):
        raise InvalidViewOption("tissue faces shape", f.shape, "(m, 3) integers, m >= 1")
    if f.min() < 0 or f.max() >= n_vertices:
        raise InvalidViewOption(
            "tissue face index", int(f.max()), f"in [0, {n_vertices - 1}] (vertex count)"
        )
    return f.astype(np.int32)


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals (n, 3), float32."""
    v = np.asarray(vertices, dtype=np.float64)
    tri = v[faces]
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n = np.zeros_like(v)
    for k in range(3):
        np.add.at(n, faces[:, k], fn)
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    return (n / np.where(norm > 0, norm, 1.0)).astype(np.float32)
