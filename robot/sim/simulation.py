"""The robot-and-tissue simulation: fixed physics rate, joint targets in, ground truth out.

Usage::

    from robot.sim.simulation import Simulation, SimConfig

    sim = Simulation(SimConfig())            # builds the scene from the URDF (~0.2 s)
    sim.set_solution(ik.solve(tip_l, tip_r, view_dir))   # or sim.set_targets({"rail_1": ...})
    frames = sim.step(10, render=True)        # 10 x 5 ms; every 60 FPS frame that fell due
    r = sim.reading()                         # SimReading: per tool force, tip pose, RCM error
    sim.step(10, render=lambda k: k % 10 == 0)   # render only the frames you consume

`step(n)` returns the frames (Frame(image, t_exposure_s, index)) that fell due during its n
steps, rendered as each one fell due; without `render` it renders none (and returns []), so
a caller pays only for the frames it consumes. `frame_due()` / `render()` describe the
latest step only: after `step(10)` they miss the frames of the nine before it.

Targets are slew-limited (`max_speed_m_per_s`, `max_speed_rad_per_s`) before they reach the
position actuators, so a jump in the request is ramped, never stepped into the tissue.
The RCM error of an instrument is the distance of its simulated proximal shaft line (the part
through the port, before the wrist) from the RCM point the IK commanded (`set_solution`; the
home RCMs until then); for the endoscope it is the distance of its shaft line from the
incision. `port_clearance_m` is the port radius minus the shaft line's distance from the port
centre minus the shaft radius (> 0: inside the port). The shafts collide with each other;
`SimReading.shaft_contacts` lists the active shaft-shaft contacts (the tool force counts
tip-tissue contacts only).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import NamedTuple

import mujoco
import numpy as np

from robot.errors import InvalidSimOption, ToolPunchedThrough
from robot.geometry import SIDES
from robot.kinematics.frames import point_line_distance
from robot.kinematics.rcm_ik import RcmSolution
from robot.sim.contact import ContactForce, geom_tool_table, tool_contact_forces
from robot.sim.guards import check_force, check_punch_through, check_step
from robot.sim.randomize import DomainRandomizer, RandomizationConfig
from robot.sim.render import EndoscopeRenderer, Frame, FramePacer
from robot.sim.scene import SceneConfig, SceneModel, build_scene
from robot.sim.shaft_contact import ShaftContact, shaft_contacts, shaft_geom_table
from robot.sim.tissue import graded_axis_m

__all__ = ["ShaftReading", "SimConfig", "SimReading", "Simulation", "ToolReading"]


@dataclass(frozen=True)
class SimConfig:
    """Simulation options (SI units)."""

    scene: SceneConfig = field(default_factory=SceneConfig)
    render_size_px: int = 384
    frame_rate_hz: float = 60.0
    max_speed_m_per_s: float = 0.05
    max_speed_rad_per_s: float = 1.0
    force_limit_n: float = 25.0
    punch_limit_m: float = 0.002

    def __post_init__(self) -> None:
        if not isinstance(self.render_size_px, int) or not 16 <= self.render_size_px <= 2048:
            raise InvalidSimOption("render_size_px", self.render_size_px, "an int in [16, 2048]")
        dt = self.scene.tissue.timestep_s
        if not 0 < self.frame_rate_hz <= 1 / dt:
            raise InvalidSimOption("frame_rate_hz", self.frame_rate_hz, f"in (0, {1 / dt:g}] Hz")
        for name in (
            "max_speed_m_per_s",
            "max_speed_rad_per_s",
            "punch_limit_m",
        ):
            if not getattr(self, name) > 0:
                raise InvalidSimOption(name, getattr(self, name), "> 0")
        if not self.force_limit_n > 5.0:
            raise InvalidSimOption("force_limit_n", self.force_limit_n, "> 5 N")


class ShaftReading(NamedTuple):
    """Where a shaft runs relative to its RCM and the port [m]."""

    rcm_error_m: float
    port_distance_m: float
    port_clearance_m: float


class ToolReading(NamedTuple):
    """Ground truth of one instrument at the reading's time."""

    contact: ContactForce
    T_world_tip: np.ndarray
    """Measured tip pose (4x4) [m]."""
    shaft: ShaftReading


class SimReading(NamedTuple):
    """Everything measured at one instant (the state the latest contacts were solved at)."""

    t_s: float
    tools: dict[str, ToolReading]
    camera_shaft: ShaftReading
    T_world_camera: np.ndarray
    closure_residual_m: float
    shaft_contacts: tuple[ShaftContact, ...] = ()
    """Active contacts between two shafts (endoscope-instrument, instrument-instrument)."""


class Simulation:
    """Steps the scene at 1/dt (200 Hz), takes joint targets, reports forces and RCM errors."""

    def __init__(self, config: SimConfig | None = None, scene: SceneModel | None = None) -> None:
        self.config = cfg = config or SimConfig()
        self.scene = scene or build_scene(cfg.scene)
        m = self.model = self.scene.model
        self.data = mujoco.MjData(m)
        self.dt_s = float(m.opt.timestep)
        self.pacer = FramePacer(self.dt_s, cfg.frame_rate_hz)
        self.renderer = EndoscopeRenderer(m, cfg.render_size_px)
        self.actuator_names = tuple(m.actuator(i).name for i in range(m.nu))
        self._act_index = {n: i for i, n in enumerate(self.actuator_names)}
        linear = np.array(
            [m.jnt_type[m.actuator_trnid[i, 0]] == mujoco.mjtJoint.mjJNT_SLIDE for i in range(m.nu)]
        )
        self._rate = np.where(linear, cfg.max_speed_m_per_s, cfg.max_speed_rad_per_s) * self.dt_s
        self._lo, self._hi = m.actuator_ctrlrange[:, 0].copy(), m.actuator_ctrlrange[:, 1].copy()
        self._site = {
            n: m.site(n).id
            for n in (
                "tip_left",
                "tip_right",
                "insert_link_left",
                "insert_link_right",
                "camera_shaft",
                "camera",
                "port",
            )
        }
        self._closure_sites = np.array(
            [[m.site(a).id, m.site(b).id] for a, b in self.scene.closures]
        )
        d0 = mujoco.MjData(m)
        mujoco.mj_kinematics(m, d0)
        self._normal_w = self.scene.tissue.normal_w(d0)  # the shell's body is static
        self._tissue_centre_w = np.array(d0.xpos[self.scene.tissue.body_id])
        self._R_tissue = d0.xmat[self.scene.tissue.body_id].reshape(3, 3).copy()
        tcfg = self.scene.config.tissue
        self._shell_half_m = tcfg.half_width_m
        # Vertices within 3/4 of the widest cell: at least one lies under a tip on the shell.
        self._reach_m = 0.75 * float(np.diff(graded_axis_m(tcfg)).max())
        # RCM points in the platform frame: the platform-fixed rcm_* sites.
        pb = m.body("platform").id
        R, p = d0.xmat[pb].reshape(3, 3), d0.xpos[pb]
        self._rcm_p = {s: R.T @ (d0.site(f"rcm_{s}").xpos - p) for s in SIDES}
        self._geom_tool = geom_tool_table(m.ngeom, [self.scene.tip_geoms[s] for s in SIDES])
        self._geom_shaft = shaft_geom_table(m.ngeom, self.scene.shaft_geoms)
        self._forces: list[ContactForce] = []
        self.reset()

    # -- set-up -----------------------------------------------------------------------------

    def _rcm_points(self, sol: RcmSolution) -> dict[str, np.ndarray]:
        T = sol.T_world_platform
        return {side: T[:3, :3] @ self._rcm_p[side] + T[:3, 3] for side in SIDES}

    def reset(self) -> None:
        """Back to t = 0 at the home configuration, targets = home, no frames taken."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[:] = self.scene.qpos_home
        self._target = self.scene.ctrl_home.copy()
        d.ctrl[:] = self._target
        self._rcm_ref = self._rcm_points(self.scene.home)
        self._steps = 0
        self._t_state_s = 0.0
        mujoco.mj_forward(m, d)
        self._update_forces()

    def set_targets(self, joint_targets: Mapping[str, float]) -> None:
        """Joint targets by actuated joint name [m or rad], clamped to the actuator's range;
        unnamed joints keep their target. Each step moves the commands toward them at <=
        `max_speed_m_per_s` / `max_speed_rad_per_s`."""
        for name, value in joint_targets.items():
            i = self._act_index.get(name)
            if i is None:
                raise InvalidSimOption("joint target", name, list(self.actuator_names))
            v = float(value)
            if not math.isfinite(v):
                raise InvalidSimOption(f"joint target {name}", value, "a finite number")
            self._target[i] = min(max(v, self._lo[i]), self._hi[i])

    def set_solution(self, solution: RcmSolution) -> None:
        """Targets from an RCM IK solution; its RCM points become the RCM-error references."""
        self.set_targets(solution.joint_targets)
        self._rcm_ref = self._rcm_points(solution)

    # -- stepping ---------------------------------------------------------------------------

    def step(self, n: int = 1, render: bool | Callable[[int], bool] = False) -> list[Frame]:
        """Advance n physics steps (checks each one; raises a SimError naming the sim time)
        and return the frames that fell due during them, in order.

        Frame k (of `frame_rate_hz`, sim time) shows the first state at or after k / rate
        [s]; it is rendered right after the step that solved that state, so no frame is lost
        whatever n is. render: False (default) renders none and returns [] (no render cost);
        True renders every due frame; a predicate on the frame number k renders those it
        accepts (it is called once for every frame that falls due, rendered or not), e.g.
        `lambda k: k % 10 == 0` for an estimator that reads every 10th frame.
        """
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise InvalidSimOption("n", n, "an int >= 0 (physics steps)")
        if not (isinstance(render, bool) or callable(render)):
            raise InvalidSimOption("render", render, "True, False or a predicate on the frame")
        m, d = self.model, self.data
        frames: list[Frame] = []
        for _ in range(n):
            d.ctrl[:] += np.clip(self._target - d.ctrl, -self._rate, self._rate)
            self._t_state_s = d.time
            mujoco.mj_step(m, d)
            self._steps += 1
            check_step(d, self._t_state_s)
            self._check_tools()
            if render is not False:
                k = self.pacer.frame_at_step(self._steps - 1)
                if k is not None and (render is True or render(k)):
                    frames.append(self.render())
        return frames

    def _update_forces(self) -> None:
        self._forces = tool_contact_forces(
            self.model,
            self.data,
            self._geom_tool,
            len(SIDES),
            self.scene.tissue.flex_id,
            self._normal_w,
        )

    def _check_tools(self) -> None:
        d, cfg = self.data, self.config
        verts = None
        self._update_forces()
        for side, f in zip(SIDES, self._forces, strict=True):
            check_force(f.force_n, cfg.force_limit_n, self._t_state_s, f"tip_{side}")
            centre = d.site_xpos[self._site[f"tip_{side}"]]
            low = centre - self.scene.config.tip_radius_m * self._normal_w
            # Only a tip touching, or lower than 5 mm above the rest surface, can be through it.
            local = self._R_tissue.T @ (low - self._tissue_centre_w)
            if not (f.n_contacts or local[2] < 0.005):
                continue
            if max(abs(local[0]), abs(local[1])) > self._shell_half_m:
                # Over the wall (visual only, rigid in reality): below its plane is through it.
                if -local[2] > cfg.punch_limit_m:
                    raise ToolPunchedThrough(
                        f"tip_{side}",
                        self._t_state_s,
                        float(-local[2]),
                        cfg.punch_limit_m,
                        "the wall around the shell",
                    )
                continue
            if verts is None:
                verts = self.scene.tissue.vertices_w(d)
            check_punch_through(
                f"tip_{side}",
                low,
                verts,
                self._normal_w,
                self.scene.config.tissue.radius_m,
                cfg.punch_limit_m,
                self._t_state_s,
                reach_m=self._reach_m,
            )

    @property
    def time_s(self) -> float:
        """Time of the state the latest readings were solved at [s]."""
        return self._t_state_s

    @property
    def steps(self) -> int:
        return self._steps

    # -- readings ---------------------------------------------------------------------------

    def contact_force(self, side: str) -> ContactForce:
        """Force of the tissue on instrument `side`'s tip (world frame) [N]."""
        if side not in SIDES:
            raise InvalidSimOption("side", side, list(SIDES))
        return self._forces[SIDES.index(side)]

    def _pose(self, site: str) -> np.ndarray:
        i = self._site[site]
        T = np.eye(4)
        T[:3, :3] = self.data.site_xmat[i].reshape(3, 3)
        T[:3, 3] = self.data.site_xpos[i]
        return T

    def _shaft(self, site: str, ref_w: np.ndarray, radius_m: float) -> ShaftReading:
        T = self._pose(site)
        p, u = T[:3, 3], -T[:3, 2]
        port = self.data.site_xpos[self._site["port"]]
        dist = point_line_distance(port, p, u)
        return ShaftReading(
            point_line_distance(ref_w, p, u),
            dist,
            self.scene.config.port_radius_m - dist - radius_m,
        )

    def closure_residual_m(self) -> float:
        """Largest loop-closure distance (site to site) [m]."""
        x = self.data.site_xpos
        return float(
            np.linalg.norm(
                x[self._closure_sites[:, 0]] - x[self._closure_sites[:, 1]], axis=1
            ).max()
        )

    def reading(self) -> SimReading:
        """Forces, tip poses, RCM errors and the closure residual at `time_s`."""
        radius = self.scene.shaft_radius_m
        tools = {
            side: ToolReading(
                self.contact_force(side),
                self._pose(f"tip_{side}"),
                self._shaft(f"insert_link_{side}", self._rcm_ref[side], radius[side]),
            )
            for side in SIDES
        }
        port = self.data.site_xpos[self._site["port"]].copy()
        return SimReading(
            self._t_state_s,
            tools,
            self._shaft("camera_shaft", port, radius["camera"]),
            self._pose("camera"),
            self.closure_residual_m(),
            shaft_contacts(self.model, self.data, self._geom_shaft),
        )

    def randomizer(self, config: RandomizationConfig | None = None) -> DomainRandomizer:
        """Randomisation hooks over the endoscope camera and light, the tissue and wall
        materials and the tissue stiffness (no recompiling; draw before contact)."""
        return DomainRandomizer(
            self.model,
            cameras=["endoscope"],
            lights=["endoscope_light"],
            tissue_material=list(self.scene.tissue_materials),
            tissue=self.scene.tissue,
            config=config,
            renderer=self.renderer,
        )

    # -- rendering --------------------------------------------------------------------------

    def _state_index(self) -> int:
        # After n steps the kinematics (and contacts) are those of state n - 1 (time t_state).
        return max(self._steps - 1, 0)

    def frame_due(self) -> bool:
        """True when the latest step's state is one of the 60 FPS frames (frame k: k/60 s).

        The latest step only: to get every frame of a multi-step call use step(n, render=...).
        """
        return self.frame_index() is not None

    def frame_index(self) -> int | None:
        """The frame number the current state is (for an AsyncEndoscopeRenderer), or None."""
        return self.pacer.frame_at_step(self._state_index()) if self._steps > 0 else None

    def render(self) -> Frame:
        """The endoscope view of the current state, stamped with its sim time."""
        return self.renderer.render(
            self.data,
            "endoscope",
            t_exposure_s=self._t_state_s,
            index=self.pacer.frame_at_step(self._state_index()),
        )

    def close(self) -> None:
        self.renderer.close()

    def __enter__(self) -> Simulation:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
