"""meshcat geometry the view needs beyond meshcat's own (imported lazily, with meshcat):
z-axis unit cylinders and cones, a tissue mesh with morph targets, a text sprite."""

from __future__ import annotations

import numpy as np

__all__ = ["cone_z", "morph_mesh", "sprite_text", "unit_cylinder_z"]

# three.js cylinders run along y; this turns y into z and puts the base at z = 0.
_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])


def _lifted(height: float) -> np.ndarray:
    """The intrinsic transform, transposed: meshcat flattens it row by row and three.js reads
    `matrix` column by column."""
    T = _Y_TO_Z.copy()
    T[2, 3] = height / 2
    return T.T


def unit_cylinder_z(radius_m: float, segments: int = 16) -> object:
    """A cylinder from z = 0 to z = 1 (scale it along z for a length)."""
    import meshcat.geometry as mg

    class _Cyl(mg.Cylinder):
        def intrinsic_transform(self) -> np.ndarray:
            return _lifted(1.0)

    c = _Cyl(1.0, radius_m)
    c.radialSegments = segments
    return c


def cone_z(height_m: float, radius_m: float, segments: int = 16) -> object:
    """A cone with its base at z = 0 and its point at z = height_m."""
    import meshcat.geometry as mg

    class _Cone(mg.Cylinder):
        def intrinsic_transform(self) -> np.ndarray:
            return _lifted(height_m)

    c = _Cone(height_m, radiusTop=0.0, radiusBottom=radius_m)
    c.radialSegments = segments
    return c


def morph_mesh(
    vertices: np.ndarray,
    faces: np.ndarray,
    normals: np.ndarray,
    morph_vertices: list[np.ndarray],
    morph_normals: list[np.ndarray],
) -> object:
    """A triangle mesh whose shape the animation blends between morph targets (three.js
    `morphAttributes`); its material must set morphTargets / morphNormals (three r129)."""
    import meshcat.geometry as mg

    class _Morph(mg.Geometry):
        def lower(self, object_data: object) -> dict:
            pack = mg.pack_numpy_array
            v = np.asarray(vertices, dtype=np.float32)
            return {
                "uuid": self.uuid,
                "type": "BufferGeometry",
                "data": {
                    "attributes": {
                        "position": pack(v.T),
                        "normal": pack(np.asarray(normals, dtype=np.float32).T),
                    },
                    "index": pack(np.asarray(faces, dtype=np.uint32).T),
                    "morphAttributes": {
                        "position": [pack(np.asarray(m, np.float32).T) for m in morph_vertices],
                        "normal": [pack(np.asarray(m, np.float32).T) for m in morph_normals],
                    },
                    "morphTargetsRelative": False,
                },
            }

    return _Morph()


def sprite_text(text: str, font_size: int = 22) -> object:
    """A camera-facing label (meshcat's `_text` canvas texture on a three.js Sprite)."""
    import meshcat.geometry as mg

    class _TextTexture(mg.Texture):
        def lower(self, object_data: object) -> dict:
            return {
                "uuid": self.uuid,
                "type": "_text",
                "text": text,
                "font_size": font_size,
                "font_face": "sans-serif",
            }

    class _SpriteMaterial(mg.GenericMaterial):
        _type = "SpriteMaterial"

    class _Sprite(mg.Object):
        _type = "Sprite"

    material = _SpriteMaterial(map=_TextTexture(), transparent=True)
    return _Sprite(mg.Box([1, 1, 1]), material)
