"""Bench indentation scene: a tissue patch, a blunt instrument tip, an endoscope view and a light.

Like the paper's data collection: the tip presses slowly into the tissue (ramped, never
stepped), holds a force level (0-5 N), and may drag tangentially while pressed (traction).

Usage::

    from robot.sim.bench_scene import BenchConfig, BenchScene

    scene = BenchScene(BenchConfig(texture_seed=3))   # compiles (~0.3 s)
    scene.set_target(depth_m=0.006, traction_m=0.0)  # moved at <= max_speed_m_per_s
    samples = scene.step(400)                         # list[BenchSample], one per step
    scene.hold_force(3.0)                             # closed loop: ramp depth to 3 N, hold
    scene.run_until_settled()                         # steps until |F - 3 N| < tol
    scene.set_target(traction_m=0.003)                # drag while pressed
    f = scene.contact_force()                         # ContactForce(force_w_n, force_n, ...)
    if scene.frame_due():                             # 60 FPS of sim time
        frame = scene.render("oblique")               # Frame(image, t_exposure_s, index)
    scene.randomizer().apply(seed)                    # before contact (stiffness too)
    scene.close()

Views: `VIEWS` = frontal, lateral, oblique (named cameras, each with its own light, which is
the only one on while that view renders). Depth is measured along the tool axis from the
touching point (0 = tip touching the undeformed surface, > 0 into the tissue); traction is a
tangential displacement [m] at `traction_heading_rad` in the tissue plane (+y by default,
across the tool's tilt plane). Every step checks for NaN, an exploding
force, punch-through and MuJoCo warnings, and raises a typed SimError naming the sim time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import mujoco
import numpy as np

from robot.errors import InvalidSimOption
from robot.sim.contact import ContactForce, tip_contact_force
from robot.sim.guards import check_force, check_punch_through, check_step
from robot.sim.look import TissueLook, light_attenuation, load_look
from robot.sim.optics import OpticsConfig
from robot.sim.randomize import DomainRandomizer, RandomizationConfig
from robot.sim.render import EndoscopeRenderer, Frame, FramePacer
from robot.sim.texture import mucosa_texture
from robot.sim.tissue import (
    TissueConfig,
    TissueHandle,
    apply_physics_options,
    tissue_preset,
    tissue_spec,
)

__all__ = ["VIEWS", "BenchConfig", "BenchSample", "BenchScene", "ViewPreset"]


class ViewPreset(NamedTuple):
    """Camera placement around the contact site: spherical coordinates [m, rad]."""

    distance_m: float
    elevation_rad: float
    azimuth_rad: float


VIEWS: dict[str, ViewPreset] = {
    "frontal": ViewPreset(0.034, math.radians(72.0), math.radians(200.0)),
    "lateral": ViewPreset(0.036, math.radians(22.0), math.radians(265.0)),
    "oblique": ViewPreset(0.036, math.radians(45.0), math.radians(225.0)),
}


@dataclass(frozen=True)
class BenchConfig:
    """Bench scene options (SI units). The tissue's fine-zone centre sits at `tissue_pos_m`."""

    tissue: TissueConfig = field(default_factory=lambda: tissue_preset("reference"))
    """Preset "reference" (the 15 x 15 grid) by default, not the robot scene's rings: the data
    set and the shipped estimator were made on its images, and the estimator reads the
    rings' frames 0.1-0.3 N lower (docs/physics.md). Force-depth is the same within 3 %."""
    texture_seed: int = 0
    tissue_pos_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    tool_tilt_rad: float = math.radians(20.0)
    tool_radius_m: float = 0.0025
    tool_length_m: float = 0.10
    traction_heading_rad: float = math.radians(90.0)
    kp_n_per_m: float = 5000.0
    clearance_m: float = 0.0005
    max_speed_m_per_s: float = 0.002
    max_depth_m: float = 0.015
    max_traction_m: float = 0.005
    force_gain_m_per_ns: float = 0.004
    force_limit_n: float = 25.0
    punch_limit_m: float = 0.002
    size_px: int = 384
    fovy_deg: float = 70.0
    msaa_samples: int = 0
    """Offscreen multisampling; 0 like the robot scene (robot.sim.scene), so images match."""
    light_diffuse: tuple[float, float, float] = (1.0, 0.95, 0.9)
    frame_rate_hz: float = 60.0
    look: TissueLook = field(default_factory=lambda: load_look("endoscope"))
    """How the tissue and the lights are drawn (robot.sim.look; visual only)."""
    optics: OpticsConfig | None = None
    """The endoscope's lens and sensor on every frame (None: the pinhole render)."""

    def __post_init__(self) -> None:
        def need(ok: bool, name: str, valid: str) -> None:
            if not ok:
                raise InvalidSimOption(name, getattr(self, name), valid)

        need(0.0 <= self.tool_tilt_rad <= math.radians(60), "tool_tilt_rad", "in [0, 60 deg]")
        need(0.0005 <= self.tool_radius_m <= 0.005, "tool_radius_m", "in [0.5, 5] mm")
        need(0.02 <= self.tool_length_m <= 0.3, "tool_length_m", "in [0.02, 0.3] m")
        need(self.kp_n_per_m > 0, "kp_n_per_m", "> 0")
        need(0 <= self.clearance_m <= 0.01, "clearance_m", "in [0, 0.01] m")
        # Faster than ~5 mm/s the tip can tunnel through the shell (measured).
        need(0 < self.max_speed_m_per_s <= 0.005, "max_speed_m_per_s", "in (0, 0.005] m/s")
        need(0 < self.max_depth_m <= 0.02, "max_depth_m", "in (0, 0.02] m")
        fine = self.tissue.fine_half_width_m
        need(0 <= self.max_traction_m <= fine, "max_traction_m", f"in [0, {fine}] m (fine zone)")
        need(self.force_gain_m_per_ns > 0, "force_gain_m_per_ns", "> 0")
        need(self.force_limit_n > 5.0, "force_limit_n", "> 5 N")
        need(self.punch_limit_m > 0, "punch_limit_m", "> 0")
        need(
            isinstance(self.size_px, int) and 16 <= self.size_px <= 2048,
            "size_px",
            "an int in [16, 2048]",
        )
        need(10.0 <= self.fovy_deg <= 120.0, "fovy_deg", "in [10, 120] deg")
        if self.msaa_samples not in (0, 2, 4, 8):
            raise InvalidSimOption("msaa_samples", self.msaa_samples, [0, 2, 4, 8])
        need(
            0 < self.frame_rate_hz <= 1 / self.tissue.timestep_s,
            "frame_rate_hz",
            f"in (0, {1 / self.tissue.timestep_s:g}] Hz",
        )


class BenchSample(NamedTuple):
    """State after one physics step (force and pose at the same instant)."""

    t_s: float
    """Time of the state the contact force was solved at [s]."""
    depth_cmd_m: float
    depth_m: float
    """Tool displacement along its axis from the touching point [m] (measured)."""
    traction_cmd_m: float
    traction_m: float
    force_w_n: np.ndarray
    """Force of the tissue on the tip, world frame [N]."""
    force_n: float


def _xyaxes(eye: np.ndarray, target: np.ndarray) -> list[float]:
    back = (eye - target) / np.linalg.norm(eye - target)  # camera +z points away from the view
    x = np.cross([0.0, 0.0, 1.0], back)
    x /= np.linalg.norm(x)
    y = np.cross(back, x)
    return [*x, *y]


class BenchScene:
    """The compiled bench scene: tissue, tool on two driven slides, three views with lights."""

    def __init__(self, config: BenchConfig | None = None) -> None:
        self.config = cfg = config or BenchConfig()
        self.model = self._compile(cfg)
        self.data = mujoco.MjData(self.model)
        self.tissue = TissueHandle(self.model, cfg.tissue)
        m = self.model
        self._press_q = m.jnt_qposadr[m.joint("press").id]
        self._drag_q = m.jnt_qposadr[m.joint("drag").id]
        self._tip_geoms = np.array([m.geom("tip").id])
        self._tool_body = m.body("tool").id
        self._tip_c = np.array([0.0, 0.0, cfg.tissue.radius_m + cfg.tool_radius_m])
        d0 = mujoco.MjData(m)
        mujoco.mj_kinematics(m, d0)
        self._normal_w = self.tissue.normal_w(d0)  # +z: the bench shell lies flat
        self._renderer = EndoscopeRenderer(m, cfg.size_px, optics=cfg.optics)
        self.pacer = FramePacer(m.opt.timestep, cfg.frame_rate_hz)
        self._light_ids = {v: m.light(f"light_{v}").id for v in VIEWS}
        self.reset()

    # -- building ---------------------------------------------------------------------------

    @staticmethod
    def _compile(cfg: BenchConfig) -> mujoco.MjModel:
        spec = tissue_spec(
            cfg.tissue,
            texture_rgb=mucosa_texture(cfg.texture_seed),
            pos_m=cfg.tissue_pos_m,
            look=cfg.look,
        )
        apply_physics_options(spec, cfg.tissue)
        spec.visual.headlight.ambient = [0.12, 0.12, 0.12]
        spec.visual.headlight.diffuse = [0.15 * cfg.look.light_diffuse_scale] * 3
        spec.visual.headlight.specular = [0.0, 0.0, 0.0]
        spec.visual.map.znear = 0.01
        spec.visual.quality.offsamples = cfg.msaa_samples
        spec.visual.global_.offwidth = spec.visual.global_.offheight = max(640, cfg.size_px)
        world = spec.worldbody
        centre = np.array(cfg.tissue_pos_m, dtype=float)
        bg = spec.add_material(name="bg", rgba=[0.35, 0.12, 0.12, 1.0])
        world.add_geom(
            name="bg",
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[0.2, 0.2, 0.01],
            pos=centre + np.array([0, 0, -0.04]),
            material=bg.name,
            contype=0,
            conaffinity=0,
        )
        target = centre + np.array([0.0, 0.0, 0.002])
        for name, v in VIEWS.items():
            eye = target + v.distance_m * np.array(
                [
                    math.cos(v.elevation_rad) * math.cos(v.azimuth_rad),
                    math.cos(v.elevation_rad) * math.sin(v.azimuth_rad),
                    math.sin(v.elevation_rad),
                ]
            )
            cam = world.add_camera(name=name, pos=eye, fovy=cfg.fovy_deg)
            cam.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
            cam.alt.xyaxes = _xyaxes(eye, target)
            # The endoscope's light sits beside its lens, looking where it looks.
            look = (target - eye) / np.linalg.norm(target - eye)
            specular = 0.4 if cfg.look.light_specular is None else cfg.look.light_specular
            # Exposure: the view's light scaled so the tissue at the target is as bright as
            # seen head-on (an endoscope's auto-exposure), within the look's cap.
            gain = min(cfg.look.exposure_max, 1.0 / max(math.sin(v.elevation_rad), 1e-3))
            world.add_light(
                name=f"light_{name}",
                pos=eye + np.array([0.0, 0.0, 0.004]),
                dir=look,
                diffuse=[c * cfg.look.light_diffuse_scale * gain for c in cfg.light_diffuse],
                specular=[specular * gain] * 3,
                cutoff=60.0,
                exponent=2.0,
                castshadow=False,
                active=True,
                attenuation=list(light_attenuation(cfg.look, v.distance_m)),
            )
        # Tool: world -> drag (tangential slide) -> press (slide along the tool axis).
        axis_up = np.array([math.sin(cfg.tool_tilt_rad), 0.0, math.cos(cfg.tool_tilt_rad)])
        heading = np.array(
            [math.cos(cfg.traction_heading_rad), math.sin(cfg.traction_heading_rad), 0.0]
        )
        drag = world.add_body(name="tool_base", pos=centre, gravcomp=1.0)
        drag.add_joint(
            name="drag", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=heading, damping=5.0, armature=0.05
        )
        drag.add_geom(
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[0.001, 0, 0],
            mass=0.05,
            contype=0,
            conaffinity=0,
            group=4,
        )
        tool = drag.add_body(name="tool", gravcomp=1.0)
        tool.add_joint(
            name="press",
            type=mujoco.mjtJoint.mjJNT_SLIDE,
            axis=-axis_up,
            damping=5.0,
            armature=0.05,
        )
        # At press = 0 the tip's lowest point touches the undeformed surface (flex radius up).
        tip_c = np.array([0.0, 0.0, cfg.tissue.radius_m + cfg.tool_radius_m])
        steel = spec.add_material(
            name="steel", rgba=[0.75, 0.75, 0.78, 1.0], specular=0.9, shininess=0.9
        )
        sleeve = spec.add_material(
            name="sleeve", rgba=[0.12, 0.12, 0.13, 1.0], specular=0.3, shininess=0.3
        )
        tool.add_geom(
            name="tip",
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[*tip_c, *(tip_c + cfg.tool_length_m * axis_up)],
            size=[cfg.tool_radius_m, 0, 0],
            material=steel.name,
            mass=0.05,
            condim=3,
            friction=[cfg.tissue.friction, 0.005, 0.0001],
        )
        tool.add_geom(
            name="sleeve",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            fromto=[
                *(tip_c + 0.3 * cfg.tool_length_m * axis_up),
                *(tip_c + cfg.tool_length_m * axis_up),
            ],
            size=[cfg.tool_radius_m * 1.08, 0, 0],
            material=sleeve.name,
            contype=0,
            conaffinity=0,
            mass=0.0,
        )
        for name, lim in (
            ("press", (-0.01, cfg.max_depth_m)),
            ("drag", (-cfg.max_traction_m, cfg.max_traction_m)),
        ):
            act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
            act.set_to_position(kp=cfg.kp_n_per_m, dampratio=1.0)
            act.ctrlrange = list(lim)
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        return spec.compile()

    # -- control ----------------------------------------------------------------------------

    @property
    def views(self) -> tuple[str, ...]:
        """Camera presets that `render` accepts."""
        return tuple(VIEWS)

    def reset(self) -> None:
        """Back to t = 0: tool `clearance_m` above the surface, no traction, no frames taken."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self._press_q] = -self.config.clearance_m
        self._cmd = np.array([-self.config.clearance_m, 0.0])  # press, drag
        self._goal = self._cmd.copy()
        self._force_target_n: float | None = None
        self._steps = 0
        self._t_state_s = 0.0
        self.data.ctrl[:] = self._cmd
        mujoco.mj_forward(self.model, self.data)
        self._last_force = self.contact_force()

    def set_target(self, depth_m: float | None = None, traction_m: float | None = None) -> None:
        """Goals for depth and traction [m]; the command moves there at <= max_speed_m_per_s."""
        cfg = self.config
        if depth_m is not None:
            if not -0.01 <= depth_m <= cfg.max_depth_m:
                raise InvalidSimOption("depth_m", depth_m, f"in [-0.01, {cfg.max_depth_m}] m")
            self._goal[0] = depth_m
            self._force_target_n = None
        if traction_m is not None:
            lim = cfg.max_traction_m
            if not -lim <= traction_m <= lim:
                raise InvalidSimOption("traction_m", traction_m, f"in [{-lim}, {lim}] m")
            self._goal[1] = traction_m

    def hold_force(self, force_n: float | None) -> None:
        """Closed-loop depth: ramp (rate-limited) to tip force `force_n` [N]; None stops."""
        if force_n is not None and not 0.0 <= force_n <= 6.0:
            raise InvalidSimOption("force_n", force_n, "in [0, 6] N")
        self._force_target_n = None if force_n is None else float(force_n)
        if force_n is None:
            self._goal[0] = self._cmd[0]

    def _advance_command(self) -> None:
        cfg, dt = self.config, self.model.opt.timestep
        vmax = cfg.max_speed_m_per_s * dt
        if self._force_target_n is not None:
            err = self._force_target_n - self._last_force.force_n
            step = float(np.clip(cfg.force_gain_m_per_ns * err * dt, -vmax, vmax))
            self._goal[0] = float(np.clip(self._cmd[0] + step, -0.01, cfg.max_depth_m))
        self._cmd += np.clip(self._goal - self._cmd, -vmax, vmax)
        self.data.ctrl[:] = self._cmd

    def step(self, n: int = 1) -> list[BenchSample]:
        """Advance n physics steps; one BenchSample per step. Raises a SimError on trouble."""
        out: list[BenchSample] = []
        m, d = self.model, self.data
        for _ in range(n):
            self._advance_command()
            self._t_state_s = d.time  # mj_step solves contacts for the state at this time
            mujoco.mj_step(m, d)
            self._steps += 1
            check_step(d, self._t_state_s)
            force = self.contact_force()
            self._last_force = force
            check_force(force.force_n, self.config.force_limit_n, self._t_state_s, "tip")
            self._check_punch()
            out.append(
                BenchSample(
                    self._t_state_s,
                    float(self._cmd[0]),
                    self.depth_m,
                    float(self._cmd[1]),
                    self.traction_m,
                    force.force_w_n,
                    force.force_n,
                )
            )
        return out

    def run_until_settled(self, tol_n: float = 0.02, max_s: float = 10.0) -> list[BenchSample]:
        """Step until the command reached its goal (or the held force is within tol_n [N])."""
        out: list[BenchSample] = []
        n_max = round(max_s / self.model.opt.timestep)
        still = 0
        for _ in range(n_max):
            s = self.step()[0]
            out.append(s)
            done = bool(self._cmd[1] == self._goal[1]) and (
                abs(s.force_n - self._force_target_n) < tol_n
                if self._force_target_n is not None
                else bool(self._cmd[0] == self._goal[0])
            )
            still = still + 1 if done else 0
            if still >= 20:
                break
        return out

    # -- readings ---------------------------------------------------------------------------

    @property
    def time_s(self) -> float:
        """Simulated time [s] of the state the latest force/kinematics were solved at."""
        return self._t_state_s

    @property
    def depth_m(self) -> float:
        """Measured tool displacement along its axis from the touching point [m]."""
        return float(self.data.qpos[self._press_q])

    @property
    def traction_m(self) -> float:
        """Measured tangential displacement [m]."""
        return float(self.data.qpos[self._drag_q])

    def contact_force(self) -> ContactForce:
        """Force of the tissue on the tip (world frame) at `time_s`."""
        return tip_contact_force(
            self.model, self.data, self._tip_geoms, self.tissue.flex_id, self._normal_w
        )

    def _check_punch(self) -> None:
        d, cfg = self.data, self.config
        # Lowest point of the capsule's lower cap (the tool body only slides, never turns).
        centre = d.xpos[self._tool_body] + d.xmat[self._tool_body].reshape(3, 3) @ self._tip_c
        low = centre - cfg.tool_radius_m * self._normal_w
        check_punch_through(
            "tip",
            low,
            self.tissue.vertices_w(d),
            self._normal_w,
            cfg.tissue.radius_m,
            cfg.punch_limit_m,
            self._t_state_s,
            reach_m=1.5 * cfg.tissue.fine_cell_m,
        )

    # -- rendering --------------------------------------------------------------------------

    def randomizer(self, config: RandomizationConfig | None = None) -> DomainRandomizer:
        """Randomisation hooks over this scene's cameras, lights, tissue material and stiffness."""
        return DomainRandomizer(
            self.model,
            cameras=list(VIEWS),
            lights=[f"light_{v}" for v in VIEWS],
            tissue_material="tissue",
            tissue=self.tissue,
            config=config,
            renderer=self._renderer,
        )

    def render(self, view: str = "oblique") -> Frame:
        """Render one view of the current state, stamped with the state's time."""
        if view not in VIEWS:
            raise InvalidSimOption("view", view, list(VIEWS))
        active = self.model.light_active
        for v, lid in self._light_ids.items():
            active[lid] = v == view
        frame_k = self.pacer.frame_at_step(max(self._steps - 1, 0))
        return self._renderer.render(self.data, view, t_exposure_s=self._t_state_s, index=frame_k)

    def frame_due(self) -> bool:
        """True when the latest step's state is one of the 60 FPS frames (frame k: k/60 s).

        After n steps the kinematics and contacts are those of state n - 1 (time `time_s`).
        """
        return self._steps > 0 and self.pacer.frame_at_step(self._steps - 1) is not None

    def close(self) -> None:
        """Release the renderer."""
        self._renderer.close()

    def __enter__(self) -> BenchScene:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
