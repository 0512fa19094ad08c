"""The surgical scene in MuJoCo, generated from `urdf/para_silsrob/` (the one robot description).

`build_scene` loads the URDF with `mujoco.MjSpec.from_file` and edits the spec: the six loop
closures of `loop_closures.toml` become site-to-site `connect` equalities; position actuators
drive the rails, the camera insertion, every module joint and the jaws; a blunt contact
sphere at each `tip_*` frame (the closed jaws' rounded end); the single port at the incision;
the graded tissue shell ~100 mm below it (fine zone centred on the workspace target site)
inside a visual wall mesh that continues its texture (the opened esophageal wall); the
endoscope camera and its light at the `camera` frame. The home configuration
(`SceneModel.qpos_home`) is the RCM IK's assembled one, so the closures start satisfied.

Contacts: the shafts (the URDF's collision cylinders of the endoscope and of each
instrument's proximal and distal sections, as capsules of the same radius and length, which is
what `robot.kinematics.clearance` measures) collide with each other and with the tissue
(contype 2, conaffinity 3); the jaws and the blunt tip spheres collide with the tissue only
(contype 0, conaffinity 1 vs the flex's 1/1). The sections of one instrument do not collide
with each other (they meet at the wrist). Only tip-tissue contacts count as the tool force.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import mujoco
import numpy as np

from robot.errors import InvalidSimOption
from robot.geometry import (
    CAMERA_DEPTH_NOMINAL_M,
    CAMERA_DEPTH_RANGE_M,
    GEOMETRY,
    SIDES,
    SITE_CENTRE_W_M,
)
from robot.kinematics.model import ACTIVE_JOINTS, DEFAULT_CLOSURES, DEFAULT_URDF, load_model
from robot.kinematics.rcm_ik import RcmIkSolver, RcmSolution
from robot.sim.look import TissueLook, light_attenuation, load_look
from robot.sim.render import ENDOSCOPE_HIDDEN_GROUP
from robot.sim.texture import MucosaTextureConfig, mucosa_texture
from robot.sim.tissue import (
    TissueConfig,
    TissueHandle,
    apply_physics_options,
    texcoord_of,
    tissue_preset,
    tissue_spec,
)

__all__ = [
    "SITE_FRAMES",
    "HomePose",
    "SceneConfig",
    "SceneModel",
    "build_scene",
    "qpos_from_pinocchio",
    "scene_config",
]

SITE_FRAMES: tuple[str, ...] = (
    "platform",
    "camera_shaft",
    "camera",
    *(
        f"{k}_{s}"
        for s in SIDES
        for k in ("rcm", "yaw_link", "pitch_link", "insert_link", "shaft", "tip")
    ),
    *(f"jaw_{s}_{k}" for s in SIDES for k in (1, 2)),
)
"""Frames that get a MuJoCo site of the same name (for FK checks and readings)."""

_ARMATURE = {
    "rail": 0.5,
    "camera_insertion": 0.05,
    "yaw": 0.005,
    "pitch": 0.005,
    "insertion": 0.05,
    "wrist": 0.005,
    "roll": 0.0005,
    "jaw": 0.0005,
}
"""Reflected drive inertia [kg or kg m^2]: keeps the light links stable at dt = 5 ms."""


SHAFT_CONTYPE, SHAFT_CONAFFINITY = 2, 3
"""Collision bits of the shaft capsules: they meet each other (bit 2) and the tissue (bit 1)."""
_SHAFT_BODIES = {
    "camera_shaft": "camera",
    **{f"{k}_{s}": s for s in SIDES for k in ("insert_link", "shaft")},
}
"""Bodies whose collision cylinders are shafts -> the shaft they belong to."""

_SX, _SY, _SZ = SITE_CENTRE_W_M


class HomePose(NamedTuple):
    """The RCM IK request the scene starts from (world frame [m]): the left tip 15 mm above
    the tissue, the right tip 2 mm above its fine zone, the camera straight down."""

    tip_left_w: tuple[float, float, float] = (_SX - 0.022, _SY + 0.004, _SZ + 0.015)
    tip_right_w: tuple[float, float, float] = (_SX + 0.003, _SY - 0.003, _SZ + 0.0055)
    view_dir_w: tuple[float, float, float] = (0.0, 0.0, -1.0)
    camera_depth_m: float = CAMERA_DEPTH_NOMINAL_M


@dataclass(frozen=True)
class SceneConfig:
    """Options of the surgical scene (SI units). Gains are per actuator kind."""

    urdf_path: Path = DEFAULT_URDF
    closures_path: Path = DEFAULT_CLOSURES
    tissue: TissueConfig = field(default_factory=lambda: TissueConfig(texture_half_width_m=0.20))
    """The graded shell; its texture spans the wall around it too (`wall_half_width_m`)."""
    wall_half_width_m: float = 0.20
    """Reaches past the view's edge: the 90 deg endoscope sees +-~120 mm (+-~200 mm in the
    image corners at the cone's edge) of the tissue plane from 5-15 mm below the incision."""
    tissue_centre_w_m: tuple[float, float, float] = SITE_CENTRE_W_M
    tissue_quat_wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    """Orientation of the shell (its outward normal is the rotated +z); the wall follows."""
    texture_seed: int = 0
    tip_radius_m: float = GEOMETRY.instrument_shaft_radius_m
    port_radius_m: float = GEOMETRY.port_radius_m
    fovy_deg: float = GEOMETRY.camera_fovy_deg
    light_diffuse: tuple[float, float, float] = (1.0, 0.95, 0.9)
    kp_linear_n_per_m: float = 2.0e4
    kp_angular_nm_per_rad: float = 200.0
    kp_jaw_nm_per_rad: float = 0.5
    equality_solref: tuple[float, float] = (0.005, 1.0)
    gravity_compensation: bool = True
    msaa_samples: int = 0
    """Offscreen multisampling: 4 costs ~3x the render time of 0 here (llvmpipe)."""
    texture_px_scale: float = 0.25
    """Texture pixels per mm relative to the bench scene's (mucosa_texture `px_scale`): ~2 px/mm
    over the 400 mm wide wall, what the 384 px view at ~120 mm resolves (~1.6 px/mm)."""
    home: HomePose = field(default_factory=HomePose)
    look: TissueLook = field(default_factory=lambda: load_look("endoscope"))
    """How the tissue and the lens light are drawn (robot.sim.look; visual only)."""

    @property
    def tissue_top_z_m(self) -> float:
        """World z of the tissue's top surface at rest (for an unrotated shell): the shell's
        mid-plane at `tissue_centre_w_m` plus the flex radius its vertices carry [m]."""
        return self.tissue_centre_w_m[2] + self.tissue.radius_m

    def __post_init__(self) -> None:
        for name in ("urdf_path", "closures_path"):
            path = Path(getattr(self, name))
            if not path.is_file():
                raise InvalidSimOption(name, str(path), "an existing file")
        if not 0.001 <= self.tip_radius_m <= 0.004:
            raise InvalidSimOption("tip_radius_m", self.tip_radius_m, "in [1, 4] mm")
        if not all(math.isfinite(float(c)) for c in self.tissue_centre_w_m):
            raise InvalidSimOption(
                "tissue_centre_w_m", self.tissue_centre_w_m, "3 finite numbers [m]"
            )
        if not -0.2 <= self.tissue_centre_w_m[2] <= -0.05:
            raise InvalidSimOption(
                "tissue_centre_w_m",
                self.tissue_centre_w_m,
                "z in [-0.2, -0.05] m (below the incision)",
            )
        if not 10.0 <= self.fovy_deg <= 120.0:
            raise InvalidSimOption("fovy_deg", self.fovy_deg, "in [10, 120] deg")
        for name in (
            "kp_linear_n_per_m",
            "kp_angular_nm_per_rad",
            "kp_jaw_nm_per_rad",
            "port_radius_m",
        ):
            if not 0 < getattr(self, name) < math.inf:
                raise InvalidSimOption(name, getattr(self, name), "> 0, finite")
        if self.msaa_samples not in (0, 2, 4, 8):
            raise InvalidSimOption("msaa_samples", self.msaa_samples, [0, 2, 4, 8])
        if not self.tissue.half_width_m < self.wall_half_width_m <= 0.5:
            raise InvalidSimOption(
                "wall_half_width_m",
                self.wall_half_width_m,
                f"in ({self.tissue.half_width_m}, 0.5] m",
            )
        if self.tissue.texture_half_width_m not in (0.0, self.wall_half_width_m):
            raise InvalidSimOption(
                "tissue.texture_half_width_m",
                self.tissue.texture_half_width_m,
                f"0 or wall_half_width_m={self.wall_half_width_m} (seamless)",
            )
        timeconst, dampratio = self.equality_solref
        # MuJoCo replaces a mixed or non-finite pair with its default, with a warning only
        if not (0 < timeconst < math.inf and 0 < dampratio < math.inf):
            raise InvalidSimOption(
                "equality_solref", self.equality_solref, "(timeconst > 0 [s], dampratio > 0)"
            )


@dataclass(eq=False)
class SceneModel:
    """The compiled scene and what the simulation needs to read it."""

    model: mujoco.MjModel
    config: SceneConfig
    tissue: TissueHandle
    home: RcmSolution
    tissue_materials: tuple[str, ...]
    """Materials of the tissue surface (shell, and the wall where it is a separate mesh)."""
    qpos_home: np.ndarray
    ctrl_home: np.ndarray
    """Actuator targets of the home configuration, in actuator order."""
    closures: tuple[tuple[str, str], ...]
    """(site_a, site_b) per loop closure."""
    tip_geoms: dict[str, np.ndarray]
    """Per instrument side, the geom ids that count as its tip (contact sphere + jaws)."""
    shaft_geoms: dict[str, np.ndarray]
    """Per shaft ("camera", "left", "right"), its capsule geom ids."""
    shaft_radius_m: dict[str, float]
    """Per shaft, its capsule radius [m] (the URDF's collision cylinders)."""
    compile_s: float
    """`spec.compile()` alone [s]."""
    build_s: float
    """The whole build: URDF parse, IK home, spec edits, texture, compile [s]."""


def _kind(joint: str) -> str:
    """Drive kind of an active joint: rail_3 -> rail, yaw_left -> yaw, jaw_left_1 -> jaw."""
    return joint if joint == "camera_insertion" else joint.split("_")[0]


def qpos_from_pinocchio(model: mujoco.MjModel, pin_model: object, q: np.ndarray) -> np.ndarray:
    """MuJoCo qpos (robot joints; other joints at qpos0) from a Pinocchio configuration.

    Joints are matched by name; the free joint's quaternion goes from Pinocchio's (x y z w) to
    MuJoCo's (w x y z).
    """
    qpos = model.qpos0.copy()
    for jid in range(1, pin_model.njoints):  # type: ignore[attr-defined]
        name = pin_model.names[jid]  # type: ignore[attr-defined]
        j = pin_model.joints[jid]  # type: ignore[attr-defined]
        mj = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if mj < 0:
            raise InvalidSimOption("joint", name, "a joint of the MuJoCo model (URDF mismatch)")
        adr = model.jnt_qposadr[mj]
        if j.nq == 7:
            x = q[j.idx_q : j.idx_q + 7]
            qpos[adr : adr + 7] = [x[0], x[1], x[2], x[6], x[3], x[4], x[5]]
        else:
            qpos[adr] = q[j.idx_q]
    return qpos


def _add_wall(spec: mujoco.MjSpec, cfg: SceneConfig) -> None:
    """The opened esophageal wall around the shell: a visual square annulus mesh from the
    shell's pinned border out to `wall_half_width_m`, textured with the shell's own mapping, so
    the surface is seamless. Visual only: no collision, no dofs, no elasticity cost."""
    a, b = cfg.tissue.half_width_m, cfg.wall_half_width_m
    # MuJoCo lights per vertex (as it grids planes): a ~6 mm grid keeps the endoscope's spot
    # shading smooth; cells inside the shell are left out (the flex draws them).
    side = np.linspace(a, b, max(2, round((b - a) / 0.006) + 1))
    inner = np.linspace(-a, a, max(2, round(2 * a / 0.006) + 1))
    axis = np.concatenate([-side[::-1][:-1], inner, side[1:]])
    n = len(axis)
    gx, gy = np.meshgrid(axis, axis, indexing="ij")
    xy = np.column_stack([gx.ravel(), gy.ravel()])
    faces = []
    for i in range(n - 1):
        for j in range(n - 1):
            if (
                max(abs(axis[i]), abs(axis[i + 1])) <= a + 1e-12
                and max(abs(axis[j]), abs(axis[j + 1])) <= a + 1e-12
            ):
                continue  # a cell the shell covers
            v00, v10, v11, v01 = i * n + j, (i + 1) * n + j, (i + 1) * n + j + 1, i * n + j + 1
            faces += [v00, v10, v11, v00, v11, v01]  # counter-clockwise: normal +z
    uv = texcoord_of(cfg.tissue, xy)
    # Level with the shell's rendered top face (its vertices carry the flex radius).
    z = cfg.tissue.radius_m
    verts = np.column_stack([xy, np.full(len(xy), z)])
    spec.add_mesh(
        name="wall",
        uservert=verts.ravel().tolist(),
        userface=faces,
        usertexcoord=uv.ravel().tolist(),
        inertia=mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL,
    )
    wall = spec.add_material(name="wall", specular=0.6, shininess=0.85)
    wall.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "tissue_tissue"
    spec.worldbody.add_geom(
        name="wall",
        type=mujoco.mjtGeom.mjGEOM_MESH,
        meshname="wall",
        pos=list(cfg.tissue_centre_w_m),
        quat=list(cfg.tissue_quat_wxyz),
        material=wall.name,
        contype=0,
        conaffinity=0,
        group=1,
        mass=0.0,
    )


def scene_config(physics: str = "default", **overrides: object) -> SceneConfig:
    """A SceneConfig whose tissue is preset `physics` (robot/sim/presets/tissue.toml), its
    texture spanning the wall as the default's does; `overrides` are SceneConfig fields."""
    wall = overrides.get("wall_half_width_m", SceneConfig.wall_half_width_m)
    tissue = tissue_preset(physics, texture_half_width_m=wall)
    return SceneConfig(**{"tissue": tissue, **overrides})  # type: ignore[arg-type]


def _working_distance_m(cfg: SceneConfig) -> float:
    """Lens to tissue surface at the home pose [m] (where the lens light has brightness 1)."""
    h = cfg.home
    view = np.asarray(h.view_dir_w, dtype=float)
    lens_z = h.camera_depth_m * view[2] / np.linalg.norm(view)  # the camera hangs from the port
    top_z = cfg.tissue_centre_w_m[2] + cfg.tissue.radius_m
    return float(min(max(lens_z - top_z, 0.005), 1.0))


_ABOVE_LENS_Z_M = -CAMERA_DEPTH_RANGE_M[0] * math.cos(math.radians(15.0))
"""Visual geoms whose bounding sphere stays above this height at home never reach the
endoscope's view: the lens is at least this far below the incision (its shallowest depth,
tilted by the view cone's 15 deg) and sees at most 15 + 55 deg (the 90 deg field's corner)
off straight down, so nothing above its own height is in view."""


def _hide_above_lens(model: mujoco.MjModel, qpos: np.ndarray) -> None:
    """Move the visual geoms the endoscope can never see (the platform, legs, rails, port
    ring, module links above the port, and the endoscope's own shaft, which the lens looks
    out of) to `ENDOSCOPE_HIDDEN_GROUP`: drawing them cost ~20 % of a frame for no pixel."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    camera_shaft = model.body("camera_shaft").id
    for g in range(model.ngeom):
        if model.geom_group[g] > 2 or model.geom_bodyid[g] == 0:
            continue
        low = data.geom_xpos[g][2] - model.geom_rbound[g]
        if model.geom_bodyid[g] == camera_shaft or low > _ABOVE_LENS_Z_M:
            model.geom_group[g] = ENDOSCOPE_HIDDEN_GROUP


def build_scene(config: SceneConfig | None = None) -> SceneModel:
    """Generate and compile the scene from the URDF (~0.2-0.5 s)."""
    import time

    cfg = config or SceneConfig()
    t0 = time.perf_counter()
    robot = load_model(cfg.urdf_path, cfg.closures_path)
    ik = RcmIkSolver(robot)
    h = cfg.home
    home = ik.solve(
        np.array(h.tip_left_w),
        np.array(h.tip_right_w),
        np.array(h.view_dir_w),
        camera_depth_m=h.camera_depth_m,
    )

    spec = mujoco.MjSpec.from_file(str(cfg.urdf_path))
    apply_physics_options(spec, cfg.tissue)
    spec.visual.global_.offwidth = spec.visual.global_.offheight = 640
    # The endoscope's own light is the only light (a second one costs per-pixel shading).
    spec.visual.headlight.active = 0
    spec.visual.quality.shadowsize = 0
    spec.visual.quality.offsamples = cfg.msaa_samples

    robot_bodies = [b for b in spec.bodies if b.name != "world"]
    for body in robot_bodies:
        if cfg.gravity_compensation:
            body.gravcomp = 1.0  # the controller's gravity feed-forward
    for geom in spec.geoms:
        collides = bool(geom.contype or geom.conaffinity)
        geom.contype, geom.conaffinity = 0, int(collides)
        if collides:
            geom.group = 3  # the URDF's collision copy of a visual: hidden (saves render time)
            body = geom.parent.name
            if body in _SHAFT_BODIES and geom.type == mujoco.mjtGeom.mjGEOM_CYLINDER:
                geom.type = mujoco.mjtGeom.mjGEOM_CAPSULE  # same radius and half-length
                geom.contype, geom.conaffinity = SHAFT_CONTYPE, SHAFT_CONAFFINITY
    for side in SIDES:  # an instrument's sections meet at its wrist: no self-contact
        spec.add_exclude(bodyname1=f"insert_link_{side}", bodyname2=f"shaft_{side}")

    for name in SITE_FRAMES:
        body = spec.body(name)
        if body is None:
            raise InvalidSimOption("frame", name, [b.name for b in robot_bodies])
        body.add_site(name=name, size=[0.001, 0, 0], group=5)

    # The loop-closure list as load_model read (and checked) it: one parser for both.
    closures = [(c.frame_a, c.frame_b) for c in robot.closures]
    for a, b in closures:
        for frame in (a, b):
            if spec.body(frame) is None:
                raise InvalidSimOption("loop-closure frame", frame, [x.name for x in robot_bodies])
            if spec.site(frame) is None:
                spec.body(frame).add_site(name=frame, size=[0.002, 0, 0], group=5)
        spec.add_equality(
            name=f"closure_{a}",
            type=mujoco.mjtEq.mjEQ_CONNECT,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            name1=a,
            name2=b,
            solref=list(cfg.equality_solref),
        )

    for joint in ACTIVE_JOINTS:
        j = spec.joint(joint)
        if j is None:
            raise InvalidSimOption("active joint", joint, [x.name for x in spec.joints])
        kind = _kind(joint)
        j.armature = _ARMATURE[kind]
        linear = j.type == mujoco.mjtJoint.mjJNT_SLIDE
        kp = (
            cfg.kp_linear_n_per_m
            if linear
            else cfg.kp_jaw_nm_per_rad
            if kind == "jaw"
            else cfg.kp_angular_nm_per_rad
        )
        act = spec.add_actuator(name=joint, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=kp, dampratio=1.0)
        act.ctrlrange = list(j.range)
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE

    steel = spec.add_material(
        name="tip_steel", rgba=[0.78, 0.78, 0.8, 1.0], specular=0.9, shininess=0.9
    )
    for side in SIDES:
        spec.body(f"tip_{side}").add_geom(
            name=f"tip_{side}_contact",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[cfg.tip_radius_m, 0, 0],
            material=steel.name,
            contype=0,
            conaffinity=1,
            condim=3,
            friction=[cfg.tissue.friction, 0.005, 0.0001],
            mass=0.0,
            group=1,
        )

    camera = spec.body("camera")
    camera.add_camera(name="endoscope", fovy=cfg.fovy_deg)  # frame: optical axis -z, +y up
    look = cfg.look
    light_specular = 0.35 if look.light_specular is None else look.light_specular
    camera.add_light(
        name="endoscope_light",
        pos=[0.0, 0.0, -0.001],
        dir=[0.0, 0.0, -1.0],
        diffuse=[c * look.light_diffuse_scale for c in cfg.light_diffuse],
        specular=[light_specular] * 3,
        cutoff=70.0,
        exponent=1.5,
        castshadow=False,
        attenuation=list(light_attenuation(look, _working_distance_m(cfg))),
        ambient=[0.12, 0.1, 0.1],
    )

    # Port: a dark ring at the incision (visual), its centre a site.
    world = spec.worldbody
    port = world.add_body(name="port")
    port.add_site(name="port", size=[0.002, 0, 0], group=5)
    ring = spec.add_material(name="port", rgba=[0.1, 0.1, 0.12, 1.0])
    for k in range(16):
        a0, a1 = 2 * math.pi * k / 16, 2 * math.pi * (k + 1) / 16
        r = cfg.port_radius_m + 0.002
        port.add_geom(
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            size=[0.002, 0, 0],
            fromto=[
                r * math.cos(a0),
                r * math.sin(a0),
                0.0,
                r * math.cos(a1),
                r * math.sin(a1),
                0.0,
            ],
            material=ring.name,
            contype=0,
            conaffinity=0,
            group=1,
        )

    # The bench scene's look over the texture's wider extent, at a quarter of its pixels per mm
    # (~2 px/mm, what the 384 px view resolves at the site): a ~2 MB texture stays in cache.
    extent = max(cfg.tissue.texture_half_width_m, cfg.tissue.half_width_m)
    texture = mucosa_texture(
        cfg.texture_seed,
        MucosaTextureConfig().scaled(
            extent / cfg.tissue.half_width_m, px_scale=cfg.texture_px_scale
        ),
    )
    skin = cfg.look.surface == "skin"
    tspec = tissue_spec(
        cfg.tissue,
        texture_rgb=texture,
        quat_wxyz=cfg.tissue_quat_wxyz,
        look=cfg.look,
        surround_half_width_m=cfg.wall_half_width_m if skin else 0.0,
    )
    frame = world.add_frame(pos=list(cfg.tissue_centre_w_m))
    spec.attach(tspec, frame=frame, prefix="tissue_")
    if not skin:  # the skin spans the wall too (one watertight surface)
        _add_wall(spec, cfg)
    t_compile = time.perf_counter()
    model = spec.compile()
    compile_s = time.perf_counter() - t_compile
    tissue = TissueHandle(model, cfg.tissue, name="tissue_tissue")
    materials = (tissue.name,) if skin else (tissue.name, "wall")
    # Near clip is a fraction of the model extent (~1 m here): 2 mm keeps close tools visible.
    model.vis.map.znear = 0.002 / model.stat.extent
    qpos_home = qpos_from_pinocchio(model, robot.model, home.q)
    if cfg.look.cull_above_lens:
        _hide_above_lens(model, qpos_home)
    ctrl_home = np.array([home.joint_targets[model.actuator(i).name] for i in range(model.nu)])
    tip_geoms = {}
    for side in SIDES:
        ids = [model.geom(f"tip_{side}_contact").id]
        for k in (1, 2):
            b = model.body(f"jaw_{side}_{k}").id
            ids += [
                g
                for g in range(model.ngeom)
                if model.geom_bodyid[g] == b and model.geom_conaffinity[g]
            ]
        tip_geoms[side] = np.array(ids)
    shaft_geoms: dict[str, list[int]] = {"camera": [], **{s: [] for s in SIDES}}
    for g in range(model.ngeom):
        body = model.body(model.geom_bodyid[g]).name
        if body in _SHAFT_BODIES and model.geom_contype[g] == SHAFT_CONTYPE:
            shaft_geoms[_SHAFT_BODIES[body]].append(g)
    for shaft, ids in shaft_geoms.items():
        if not ids:
            raise InvalidSimOption("shaft collision geometry", shaft, sorted(_SHAFT_BODIES))
    shaft_radius = {k: float(model.geom_size[v[0], 0]) for k, v in shaft_geoms.items()}
    return SceneModel(
        model,
        cfg,
        tissue,
        home,
        materials,
        qpos_home,
        ctrl_home,
        tuple(closures),
        tip_geoms,
        {k: np.array(v) for k, v in shaft_geoms.items()},
        shaft_radius,
        compile_s,
        time.perf_counter() - t0,
    )
