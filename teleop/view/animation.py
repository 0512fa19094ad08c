"""A meshcat animation of the run's scene frames, in a compact form meshcat's viewer plays.

meshcat's own `AnimationClip` lowers every key as a {time, value} map of doubles; three.js
(`AnimationClip.parse`) also takes `times` / `values` arrays, which go as float32 typed
arrays here (~10x smaller). Times are in seconds (fps 1). Poses become position / quaternion /
scale tracks (linear), colours `.material.color` and visibility `.visible` tracks (stepped),
the tissue one `.morphTargetInfluences[k]` track per stored shape.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from teleop.view.cue import CUE_RGB
from teleop.view.scene import SceneFrame

__all__ = ["DISCRETE", "PoseSnapshot", "RunAnimation", "quaternions_xyzw"]

DISCRETE = 2300  # THREE.InterpolateDiscrete


def quaternions_xyzw(R: np.ndarray, continuous: bool = True) -> np.ndarray:
    """Unit quaternions (x, y, z, w) of rotation matrices (k, 3, 3); `continuous`: signs chosen
    so that neighbours along k do not flip (for keys of one track)."""
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    m = R
    # four candidate forms (Shepperd): take the one with the largest pivot per matrix
    t = np.stack(
        [
            1 + m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2],
            1 + m[:, 0, 0] - m[:, 1, 1] - m[:, 2, 2],
            1 - m[:, 0, 0] + m[:, 1, 1] - m[:, 2, 2],
            1 - m[:, 0, 0] - m[:, 1, 1] + m[:, 2, 2],
        ],
        axis=1,
    )
    c = np.argmax(t, axis=1)
    s = 2.0 * np.sqrt(np.maximum(t[np.arange(len(m)), c], 1e-300))
    d21, d02, d10 = m[:, 2, 1] - m[:, 1, 2], m[:, 0, 2] - m[:, 2, 0], m[:, 1, 0] - m[:, 0, 1]
    s01, s02, s12 = m[:, 0, 1] + m[:, 1, 0], m[:, 0, 2] + m[:, 2, 0], m[:, 1, 2] + m[:, 2, 1]
    forms = np.stack(
        [
            np.stack([d21 / s, d02 / s, d10 / s, s / 4], axis=1),
            np.stack([s / 4, s01 / s, s02 / s, d21 / s], axis=1),
            np.stack([s01 / s, s / 4, s12 / s, d02 / s], axis=1),
            np.stack([s02 / s, s12 / s, s / 4, d10 / s], axis=1),
        ]
    )
    q = forms[c, np.arange(len(m))]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    if continuous:
        for i in range(1, len(q)):
            if q[i] @ q[i - 1] < 0:
                q[i] = -q[i]
    return q


def _ext(a: np.ndarray) -> object:
    import umsgpack

    return umsgpack.Ext(0x17, np.ascontiguousarray(a, dtype=np.float32).tobytes())


def _track(name: str, jstype: str, times: np.ndarray, values: object, discrete: bool) -> dict:
    t: dict = {"name": name, "type": jstype, "times": _ext(times), "values": values}
    if discrete:
        t["interpolation"] = DISCRETE
    return t


def _changes(values: Sequence[object]) -> list[int]:
    """Indices where a stepped value changes (and the first)."""
    return [i for i, v in enumerate(values) if i == 0 or v != values[i - 1]]


class RunAnimation:
    """The animation of `frames`, rooted at a visualizer path (meshcat's "/meshcat")."""

    def __init__(
        self,
        frames: Sequence[SceneFrame],
        root: str,
        tissue_t_s: Sequence[float] = (),
        static: Sequence[str] = (),
    ) -> None:
        """`tissue_t_s`: the times of the tissue's morph targets (none: no tissue tracks);
        `static`: pose paths that never move (no track: the caller places them once)."""
        if not frames:
            raise ValueError("an animation needs at least one frame")
        self.frames, self.root = list(frames), root.rstrip("/")
        self.tissue_t_s = np.asarray(tissue_t_s, dtype=float)
        self.static = set(static)

    def clips(self) -> dict[str, list[dict]]:
        """Tracks by (relative) path."""
        frames = self.frames
        t = np.array([f.t_s for f in frames], dtype=float)
        out: dict[str, list[dict]] = {}
        for path in frames[0].poses:
            if path in self.static:
                continue
            T = np.stack([f.poses[path] for f in frames])
            scale = np.linalg.norm(T[:, :3, :3], axis=1)  # column norms
            R = T[:, :3, :3] / scale[:, None, :]
            tracks = [
                _track(".position", "vector3", t, _ext(T[:, :3, 3]), False),
                _track(".quaternion", "quaternion", t, _ext(quaternions_xyzw(R)), False),
            ]
            if not np.allclose(scale, 1.0):
                tracks.append(_track(".scale", "vector3", t, _ext(scale), False))
            out[path] = tracks
        for path in frames[0].colours:
            names = [f.colours[path] for f in frames]
            idx = _changes(names)
            rgb = np.array([CUE_RGB[names[i]] for i in idx])
            out.setdefault(path, []).append(
                _track(".material.color", "color", t[idx], _ext(rgb), True)
            )
        for path in frames[0].visible:
            flags = [bool(f.visible[path]) for f in frames]
            idx = _changes(flags)
            out.setdefault(path, []).append(
                _track(".visible", "boolean", t[idx], [flags[i] for i in idx], True)
            )
        tt = self.tissue_t_s
        if len(tt) > 1:
            tracks = []
            for k in range(len(tt)):
                keys = sorted({max(k - 1, 0), k, min(k + 1, len(tt) - 1)})
                w = np.array([1.0 if i == k else 0.0 for i in keys])
                tracks.append(
                    _track(f".morphTargetInfluences[{k}]", "number", tt[keys], _ext(w), False)
                )
            out["tissue/<object>"] = tracks
        return out

    def lower(self) -> list[dict]:
        """meshcat's SetAnimation payload: one clip per path."""
        return [
            {
                "path": f"{self.root}/{path}",
                "clip": {"fps": 1, "name": "default", "tracks": tracks},
            }
            for path, tracks in self.clips().items()
        ]


def _array_header(n: int) -> bytes:
    return bytes([0x90 | n]) if n < 16 else b"\xdc" + n.to_bytes(2, "big")


def _map_header(n: int) -> bytes:
    return bytes([0x80 | n])


class PoseSnapshot:
    """ "Every node at this pose" as one meshcat set_animation message (msgpack bytes), for the
    live view: two keys (t = 0 and 1 s) of position, quaternion and scale per path. The
    message's layout is packed once; each call writes only the float32 values into it.

    `pack(poses)` equals umsgpack.packb(SetAnimation(RunAnimation(...)).lower()) for the same
    poses (a test checks), at a fraction of the cost."""

    def __init__(self, paths: Sequence[str], root: str) -> None:
        import umsgpack

        def p(x: object) -> bytes:
            return umsgpack.packb(x)

        self.paths = tuple(paths)
        out = bytearray()
        out += _map_header(4) + p("type") + p("set_animation") + p("animations")
        out += _array_header(len(self.paths))
        times = p(_ext(np.array([0.0, 1.0])))
        self._offsets: list[tuple[int, int, int]] = []  # (position, quaternion, scale)
        for path in self.paths:
            out += _map_header(2) + p("path") + p(f"{root.rstrip('/')}/{path}") + p("clip")
            out += _map_header(3) + p("fps") + p(1) + p("name") + p("default") + p("tracks")
            out += _array_header(3)
            offs = []
            for name, jstype, n in (
                (".position", "vector3", 3),
                (".quaternion", "quaternion", 4),
                (".scale", "vector3", 3),
            ):
                out += _map_header(4) + p("name") + p(name) + p("type") + p(jstype)
                out += p("times") + times + p("values")
                ext = p(_ext(np.zeros(2 * n)))
                offs.append(len(out) + len(ext) - 8 * n)
                out += ext
            self._offsets.append((offs[0], offs[1], offs[2]))
        out += p("options") + p({"play": True, "repetitions": 1}) + p("path") + p("")
        self._template = bytes(out)

    def pack(self, poses: dict[str, np.ndarray]) -> bytes:
        """The message holding `poses` (path -> 4x4, may carry a scale; every path given)."""
        T = np.stack([poses[path] for path in self.paths])
        scale = np.linalg.norm(T[:, :3, :3], axis=1)
        quat = quaternions_xyzw(T[:, :3, :3] / scale[:, None, :], continuous=False)
        two = lambda a: np.repeat(a[:, None, :], 2, axis=1).astype("<f4")  # noqa: E731
        pos, quat, scale = two(T[:, :3, 3]), two(quat), two(scale)
        out = bytearray(self._template)
        for i, (op, oq, os_) in enumerate(self._offsets):
            out[op : op + 24] = pos[i].tobytes()
            out[oq : oq + 32] = quat[i].tobytes()
            out[os_ : os_ + 24] = scale[i].tobytes()
        return bytes(out)
