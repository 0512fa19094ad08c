"""The run as a meshcat scene: what is drawn once (`RunScene.draw`) and where everything is at
one tick (`RunScene.frame`), shared by the live view and the replay.

Drawn: the robot from the URDF through Pinocchio's meshcat visualizer (the same model the
kinematics use, `robot.kinematics.model.load_model`), the deformed tissue surface, the
endoscope's view frustum, and per instrument a cue standing beside its tip along the tissue's
outward normal: the force arrow (length by the force shown, colour by band, see
`teleop.view.cue`), a white disk at the true force, a magenta bar for the haptic command and
an orange halo round the tip while the warning plays; a yellow marker over the port lights
for `event_show_s` after a clamp or collision event.

Paths are relative to the visualizer's root. `SceneFrame.poses` may carry a scale.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from robot.geometry import SITE_CENTRE_W_M
from robot.kinematics.model import RobotModel, load_model
from teleop.tick import TickState
from teleop.view.config import ViewConfig
from teleop.view.cue import CUE_RGB, cue_of
from teleop.view.errors import InvalidViewOption
from teleop.view.mesh import check_faces

__all__ = ["SIDES", "RunScene", "SceneFrame", "rgb_int"]

SIDES: tuple[str, ...] = ("left", "right")
ROBOT = "robot"
TISSUE = "tissue"
ENDOSCOPE = "endoscope"
EVENT = "event"
_TISSUE_RGB = (0.86, 0.55, 0.52)
_HEAD_M = 0.005  # arrow head length
_MIN_SCALE = 1e-4  # a zero scale would make the matrix singular
VIEW_TARGET_M = (SITE_CENTRE_W_M[0], SITE_CENTRE_W_M[1], SITE_CENTRE_W_M[2] + 0.035)
"""Where the camera looks and turns: 35 mm above the tissue's contact site (world) [m]."""


class SceneFrame(NamedTuple):
    """Where everything is at one tick."""

    t_s: float
    poses: dict[str, np.ndarray]  # path -> 4x4 (may carry a scale)
    colours: dict[str, str]  # mesh path ("<object>" node) -> a cue colour name
    visible: dict[str, bool]  # path -> shown
    tissue_vertices_m: np.ndarray  # (n, 3) float32


def rgb_int(rgb: tuple[float, float, float]) -> int:
    """0xRRGGBB of an (r, g, b) in [0, 1]."""
    r, g, b = (round(255 * c) for c in rgb)
    return (r << 16) | (g << 8) | b


def _frame_z(axis: np.ndarray) -> np.ndarray:
    """A rotation whose z is `axis` (unit)."""
    z = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _translation(p: np.ndarray, R: np.ndarray | None = None) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    T[:3, 3] = p
    return T


class RunScene:
    """The run's scene for one robot model and one tissue mesh topology (faces (m, 3))."""

    def __init__(
        self,
        faces: np.ndarray,
        config: ViewConfig | None = None,
        robot: RobotModel | None = None,
    ) -> None:
        import pinocchio as pin

        self.config = config or ViewConfig()
        self.robot = robot or load_model()
        self.faces = np.asarray(faces, dtype=np.int32)
        model = self.robot.model
        self._pin = pin
        self.visual_model = pin.buildGeomFromUrdf(
            model, str(self.robot.urdf_path), pin.GeometryType.VISUAL
        )
        self._data = model.createData()
        self._vdata = self.visual_model.createData()
        self._camera_fid = self.robot.frame_id("camera")
        self.robot_paths = tuple(
            f"{ROBOT}/visuals/{g.name}" for g in self.visual_model.geometryObjects
        )
        self._scales = [np.append(g.meshScale, 1.0) for g in self.visual_model.geometryObjects]
        self._axis: np.ndarray | None = None
        self._last_event_t_s = -math.inf

    # -- drawing ------------------------------------------------------------------------------

    def draw(
        self, vis: object, first: TickState, tissue: object | None = None, morph: bool = False
    ) -> None:
        """Draw every object into meshcat Visualizer `vis` (nothing placed yet); `tissue` is a
        geometry for the tissue (default: the first state's surface), `morph` says it has
        morph targets."""
        import meshcat.geometry as mg

        self._check(first)
        self.draw_static(vis)
        if tissue is None:
            tissue = mg.TriangularMeshGeometry(first.tissue_vertices_m, self.faces)
        vis[TISSUE].set_object(tissue, self.tissue_material(morph))  # type: ignore[index]

    def draw_static(self, vis: object) -> None:
        """Everything but the tissue: the robot, the frustum, the cues, the camera."""
        import meshcat.geometry as mg
        from pinocchio.visualize import MeshcatVisualizer

        from teleop.view.shapes import cone_z, unit_cylinder_z

        cfg = self.config
        viz = MeshcatVisualizer(self.robot.model, None, self.visual_model)
        viz.initViewer(viewer=vis)
        viz.loadViewerModel(ROBOT)
        vis["/Background"].set_property("top_color", [0.92, 0.93, 0.95])
        vis["/Background"].set_property("bottom_color", [0.62, 0.64, 0.68])
        vis["/Axes"].set_property("visible", False)
        self.set_camera(vis)
        vis[ENDOSCOPE].set_object(self._frustum())
        r = cfg.arrow_radius_m
        for side in SIDES:
            base = f"cue/{side}"
            vis[f"{base}/shaft"].set_object(unit_cylinder_z(r), self._cue_material("grey"))
            vis[f"{base}/head"].set_object(cone_z(_HEAD_M, 2.2 * r), self._cue_material("grey"))
            vis[f"{base}/truth"].set_object(
                unit_cylinder_z(2.6 * r), mg.MeshLambertMaterial(color=0xFFFFFF, opacity=0.85)
            )
            vis[f"{base}/haptic"].set_object(
                unit_cylinder_z(0.45 * r), mg.MeshLambertMaterial(color=0xC000C0)
            )
            vis[f"warning/{side}"].set_object(
                mg.Sphere(0.0055), mg.MeshLambertMaterial(color=0xFF8C00, opacity=0.35)
            )
        vis[EVENT].set_object(mg.Box([0.008, 0.008, 0.008]), mg.MeshLambertMaterial(color=0xFFD400))

    def tissue_material(self, morph: bool = False) -> object:
        import meshcat.geometry as mg

        extra = {"morphTargets": True, "morphNormals": True} if morph else {}
        return mg.MeshLambertMaterial(color=rgb_int(_TISSUE_RGB), side=2, **extra)

    def _cue_material(self, colour: str) -> object:
        import meshcat.geometry as mg

        return mg.MeshLambertMaterial(color=rgb_int(CUE_RGB[colour]))

    def set_camera(self, vis: object) -> None:
        """An oblique view of the workspace: the tissue, the tips and the robot above.

        meshcat's orbit controls turn about the three.js origin, so the scene (everything
        under the visualizer's root) is shifted to put `VIEW_TARGET_M` there; meshcat's grid
        is moved to the incision plane (world z = 0)."""
        target = np.asarray(VIEW_TARGET_M)
        eye = np.array([0.10, -0.135, 0.05])  # from the target, world frame
        vis.set_transform(_translation(-target))  # type: ignore[attr-defined]
        vis["/Grid"].set_transform(_translation(-target))
        vis["/Cameras/default"].set_transform(np.eye(4))
        # meshcat's camera sits in a y-up frame: (x, z, -y) of the world offset.
        vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(eye[0]), float(eye[2]), float(-eye[1])]
        )

    def _frustum(self) -> object:
        import meshcat.geometry as mg

        cfg = self.config
        d = cfg.frustum_depth_m
        h = d * math.tan(math.radians(cfg.fovy_deg) / 2)
        w = h * cfg.aspect
        corners = [
            np.array([sx * w, sy * h, -d]) for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))
        ]
        segments = []
        for k in range(4):  # optical axis -z (the MuJoCo camera's convention)
            segments += [np.zeros(3), corners[k], corners[k], corners[(k + 1) % 4]]
        segments += [np.zeros(3), np.array([0.0, 0.0, -d])]
        pts = np.array(segments, dtype=np.float32).T
        return mg.LineSegments(mg.PointsGeometry(pts), mg.LineBasicMaterial(color=0x00A5C8))

    # -- one tick ---------------------------------------------------------------------------

    def _check(self, state: TickState) -> None:
        nq = self.robot.model.nq
        if np.shape(state.q) != (nq,):
            raise InvalidViewOption("q shape", np.shape(state.q), f"({nq},) (the robot model)")
        v = state.tissue_vertices_m
        if np.ndim(v) != 2 or np.shape(v)[1] != 3:
            raise InvalidViewOption("tissue_vertices_m shape", np.shape(v), "(n, 3)")
        check_faces(self.faces, len(v))
        missing = [s for s in SIDES if s not in state.instruments]
        if missing:
            raise InvalidViewOption("instruments", sorted(state.instruments), f"keys {SIDES}")

    def _tissue_axis(self, vertices: np.ndarray) -> np.ndarray:
        """The tissue's mean outward normal (pointing up), fixed from the first state."""
        if self._axis is None:
            tri = np.asarray(vertices, dtype=float)[self.faces]
            n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]).sum(axis=0)
            norm = np.linalg.norm(n)
            n = n / norm if norm > 0 else np.array([0.0, 0.0, 1.0])
            self._axis = n if n[2] >= 0 else -n
        return self._axis

    def robot_poses(self, q: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """World poses of every robot visual (path -> 4x4) and T_world_camera at q."""
        pin = self._pin
        model = self.robot.model
        q = np.asarray(q, dtype=float)
        pin.forwardKinematics(model, self._data, q)
        pin.updateGeometryPlacements(model, self._data, self.visual_model, self._vdata)
        pin.updateFramePlacement(model, self._data, self._camera_fid)
        poses = {
            path: self._vdata.oMg[i].homogeneous * s[None, :]
            for i, (path, s) in enumerate(zip(self.robot_paths, self._scales, strict=True))
        }
        return poses, self._data.oMf[self._camera_fid].homogeneous.copy()

    def frame(self, state: TickState, events_since_last: bool = False) -> SceneFrame:
        """Where everything is at `state`; `events_since_last` also lights the event marker
        (for callers that sample ticks and would miss the events of skipped ones)."""
        self._check(state)
        cfg = self.config
        poses, T_wc = self.robot_poses(state.q)
        poses[ENDOSCOPE] = T_wc
        axis = self._tissue_axis(state.tissue_vertices_m)
        R = _frame_z(axis)
        colours: dict[str, str] = {}
        visible: dict[str, bool] = {}
        cam_xy = T_wc[:3, 3]
        for side in SIDES:
            inst = state.instruments[side]
            cue = cue_of(inst, cfg)
            tip = np.asarray(inst.tip_pos_m, dtype=float)
            out = tip - cam_xy
            out -= axis * (out @ axis)
            norm = np.linalg.norm(out)
            if norm < 1e-6:
                out = R[:, 1] * (1.0 if side == "left" else -1.0)
            else:
                out /= norm
            base = tip + cfg.cue_offset_m * out
            root = f"cue/{side}"
            poses[root] = _translation(base, R)
            shaft = max(cue.arrow_length_m - _HEAD_M, _MIN_SCALE)
            poses[f"{root}/shaft"] = np.diag([1.0, 1.0, shaft, 1.0])
            poses[f"{root}/head"] = _translation(np.array([0.0, 0.0, max(shaft, 0.0)]))
            poses[f"{root}/truth"] = np.diag([1.0, 1.0, 0.0008, 1.0])
            poses[f"{root}/truth"][2, 3] = cue.truth_length_m
            side_off = np.array([3.2 * cfg.arrow_radius_m, 0.0, 0.0])
            poses[f"{root}/haptic"] = _translation(side_off) @ np.diag(
                [1.0, 1.0, max(cue.haptic_length_m, _MIN_SCALE), 1.0]
            )
            poses[f"warning/{side}"] = _translation(tip)
            visible[f"warning/{side}"] = cue.warning
            colours[f"{root}/shaft/<object>"] = cue.colour
            colours[f"{root}/head/<object>"] = cue.colour
        if state.events or events_since_last:
            self._last_event_t_s = state.t_s
        poses[EVENT] = _translation(np.array([0.0, 0.0, 0.012]))
        visible[EVENT] = 0 <= state.t_s - self._last_event_t_s <= cfg.event_show_s
        return SceneFrame(
            float(state.t_s),
            poses,
            colours,
            visible,
            np.asarray(state.tissue_vertices_m, dtype=np.float32),
        )
