"""RCM-constrained IK: tool-tip targets + camera view direction -> every joint of the robot.

Closed form throughout, vectorised numpy, no Pinocchio objects per call:
- the platform pivots about the incision (software RCM): its -z axis, the endoscope shaft, is
  the view direction and passes through the incision; the platform origin sits `standoff_m`
  (the RCM depth below the platform, read from the model) above the incision, so the two
  mechanical RCMs lie in the incision plane, 8 mm either side of the camera axis;
- the camera insertion sets the camera depth below the incision;
- each instrument: the shaft passes through its mechanical RCM by construction of the
  spherical module; yaw/pitch point it at the tip target, insertion sets the distance.
Tip targets are world points, so reorienting the camera re-solves the instruments and the
tips stay put.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from robot.errors import (
    InvalidGeometry,
    JointLimitExceeded,
    MalformedUrdf,
    NonFiniteInput,
    TargetOutOfWorkspace,
)
from robot.geometry import SIDES
from robot.kinematics.model import ACTIVE_JOINTS, RobotModel, check_array
from robot.kinematics.platform import CONDITION_LIMIT, PlatformLegs

__all__ = ["RcmDiagnostics", "RcmIkConfig", "RcmIkSolver", "RcmSolution"]


@dataclass(frozen=True)
class RcmIkConfig:
    """Solver settings [m, rad]."""

    port_radius_m: float = 0.014
    instrument_shaft_radius_m: float = 0.0025
    camera_shaft_radius_m: float = 0.005
    condition_limit: float = CONDITION_LIMIT
    camera_depth_default_m: float = 0.030

    def __post_init__(self) -> None:
        for name in (
            "port_radius_m",
            "instrument_shaft_radius_m",
            "camera_shaft_radius_m",
            "condition_limit",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InvalidGeometry(name, value, "must be finite and > 0")
        if not math.isfinite(self.camera_depth_default_m):
            raise InvalidGeometry(
                "camera_depth_default_m", self.camera_depth_default_m, "must be finite"
            )


class RcmDiagnostics(NamedTuple):
    """Figures of one solve (analytic; `silsim rcm-check` verifies them by FK)."""

    platform_condition_number: float
    port_margin_m: float  # port radius minus the farthest shaft edge from the port centre [m]
    view_dir_w: np.ndarray  # unit camera optical axis
    tip_distance_from_rcm_m: np.ndarray  # (2,) left, right [m]


class RcmSolution(NamedTuple):
    """A full solve: Pinocchio configuration, actuator targets by joint name, platform pose."""

    q: np.ndarray  # (nq,) on the loop-closure manifold
    joint_targets: dict[str, float]  # every active joint -> value [m or rad]
    T_world_platform: np.ndarray  # (4, 4)
    diagnostics: RcmDiagnostics


def _vec3(value: object, name: str) -> np.ndarray:
    return check_array(value, name, (3,))


def _scalar(value: float, name: str) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise NonFiniteInput(name, value)
    return v


class RcmIkSolver:
    """Build once per model (reads and checks the module geometry), then call `solve`."""

    def __init__(self, robot: RobotModel, config: RcmIkConfig | None = None) -> None:
        self.robot = robot
        self.config = config or RcmIkConfig()
        self.legs = PlatformLegs.from_model(robot)
        m = robot.model
        pf = robot.joint_id("platform_free")

        def need(cond: bool, reason: str) -> None:
            if not cond:
                raise MalformedUrdf(str(robot.urdf_path), f"RCM IK: {reason}")

        rcm_p, tip_off = [], []
        for side in SIDES:
            ids = [robot.joint_id(f"{j}_{side}") for j in ("yaw", "pitch", "insertion", "roll")]
            need(
                [m.parents[j] for j in ids] == [pf, *ids[:3]],
                f"{side} module chain must be platform -> yaw -> pitch -> insertion -> roll",
            )
            kinds = [m.joints[j].shortname() for j in ids]
            need(kinds[:2] == ["JointModelRY", "JointModelRX"], f"yaw/pitch_{side}: {kinds}")
            for j in ids[1:]:
                need(
                    np.allclose(m.jointPlacements[j].translation, 0.0)
                    and np.allclose(m.jointPlacements[j].rotation, np.eye(3)),
                    f"joint {m.names[j]} must sit at the RCM (axes meet there)",
                )
            for j in ids[2:]:
                axis = (
                    np.asarray(m.joints[j].extract().axis)
                    if hasattr(m.joints[j].extract(), "axis")
                    else None
                )
                need(
                    axis is not None and np.allclose(axis, (0, 0, -1)),
                    f"joint {m.names[j]} must move along/about the shaft (-z)",
                )
            M_yaw = m.jointPlacements[ids[0]]
            need(np.allclose(M_yaw.rotation, np.eye(3)), f"yaw_{side} frame must be unrotated")
            rcm = m.frames[robot.frame_id(f"rcm_{side}")]
            need(
                rcm.parentJoint == pf and np.allclose(rcm.placement.translation, M_yaw.translation),
                f"rcm_{side} must be on the platform at the yaw/pitch axes' intersection",
            )
            tip = m.frames[robot.frame_id(f"tip_{side}")]
            need(
                tip.parentJoint == ids[3] and np.allclose(tip.placement.translation[:2], 0.0),
                f"tip_{side} must lie on the shaft axis",
            )
            rcm_p.append(M_yaw.translation.copy())
            tip_off.append(float(-tip.placement.translation[2]))
        self.rcm_p = np.array(rcm_p)  # (2, 3) RCMs in the platform frame
        self.tip_offset_m = np.array(tip_off)
        need(
            np.allclose(self.rcm_p[:, 1], 0.0) and abs(self.rcm_p[0, 2] - self.rcm_p[1, 2]) < 1e-12,
            "the RCMs must lie in one plane across the camera axis",
        )
        self.standoff_m = float(-self.rcm_p[0, 2])
        jc = robot.joint_id("camera_insertion")
        Mc = m.jointPlacements[jc]
        cam = m.frames[robot.frame_id("camera")]
        need(
            m.parents[jc] == pf
            and np.allclose(Mc.translation[:2], 0.0)
            and np.allclose(Mc.rotation, np.eye(3))
            and np.allclose(m.joints[jc].extract().axis, (0, 0, -1))
            and cam.parentJoint == jc
            and np.allclose(cam.placement.translation[:2], 0.0),
            "the camera shaft must run along the platform -z axis through its origin",
        )
        # camera tip z (platform) = Mc.z - offset - insertion; depth = -standoff - tip z
        self.camera_q_at_zero_depth_m = float(
            self.standoff_m + Mc.translation[2] + cam.placement.translation[2]
        )
        self.q_idx = {name: robot.q_index(name) for name in ACTIVE_JOINTS}
        self.q_idx_active = np.array([self.q_idx[n] for n in ACTIVE_JOINTS])
        self.q_idx_module = np.array(
            [[self.q_idx[f"{j}_{s}"] for j in ("yaw", "pitch", "insertion", "roll")] for s in SIDES]
        )
        iq = self.q_idx_module
        self.module_lower = m.lowerPositionLimit[iq]
        self.module_upper = m.upperPositionLimit[iq]
        self.module_names = [
            [f"{j}_{s}" for j in ("yaw", "pitch", "insertion", "roll")] for s in SIDES
        ]
        ic = self.q_idx["camera_insertion"]
        self.camera_limits = (float(m.lowerPositionLimit[ic]), float(m.upperPositionLimit[ic]))
        self.jaw_idx = np.array([[self.q_idx[f"jaw_{s}_{k}"] for k in (1, 2)] for s in SIDES])
        self.jaw_limits = (
            float(m.lowerPositionLimit[self.jaw_idx[0, 0]]),
            float(m.upperPositionLimit[self.jaw_idx[0, 0]]),
        )
        self._q0 = robot.neutral()
        shaft_reach = np.sqrt((self.rcm_p[:, :2] ** 2).sum(axis=1)).max()
        self.port_margin_m = float(
            min(
                self.config.port_radius_m - shaft_reach - self.config.instrument_shaft_radius_m,
                self.config.port_radius_m - self.config.camera_shaft_radius_m,
            )
        )

    def platform_pose(self, view_dir_w: np.ndarray, view_roll_rad: float = 0.0) -> np.ndarray:
        """T_world_platform whose -z axis is the unit view direction and whose camera axis
        passes through the incision (world origin); roll about the view axis [rad]."""
        d = _vec3(view_dir_w, "view_dir_w")
        norm = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        if norm < 1e-9:
            raise TargetOutOfWorkspace(
                "view_dir_w", d.tolist(), "must be a non-zero vector", 1e-9 - norm, unit="(norm)"
            )
        zx, zy, zz = (-d / norm).tolist()
        if zz <= 1e-6:  # camera would look up, out of the patient
            raise TargetOutOfWorkspace(
                "view_dir_w",
                d.tolist(),
                "must point into the patient (world z < 0)",
                1e-6 - zz,
                unit="(z)",
            )
        # Minimal rotation taking world z to z (Rodrigues): columns x0, y0; then roll about z.
        k = 1.0 / (1.0 + zz)
        x0 = (1.0 - k * zx * zx, -k * zx * zy, -zx)
        y0 = (-k * zx * zy, 1.0 - k * zy * zy, -zy)
        c, s = math.cos(view_roll_rad), math.sin(view_roll_rad)
        h = self.standoff_m
        return np.array(
            [
                [c * x0[0] + s * y0[0], -s * x0[0] + c * y0[0], zx, h * zx],
                [c * x0[1] + s * y0[1], -s * x0[1] + c * y0[1], zy, h * zy],
                [c * x0[2] + s * y0[2], -s * x0[2] + c * y0[2], zz, h * zz],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )

    def solve(
        self,
        tip_left_w: np.ndarray,
        tip_right_w: np.ndarray,
        view_dir_w: np.ndarray,
        camera_depth_m: float | None = None,
        view_roll_rad: float = 0.0,
        roll_rad: tuple[float, float] = (0.0, 0.0),
        jaw_rad: tuple[float, float] = (0.0, 0.0),
    ) -> RcmSolution:
        """Solve every joint [m, rad]. Tips in the world [m]; view_dir_w: camera optical axis
        (need not be unit); camera_depth_m: camera tip below the incision along the view axis
        (default from the config); roll_rad / jaw_rad: instrument roll and jaw opening
        (left, right). Raises JointLimitExceeded, TargetOutOfWorkspace, SingularConfiguration,
        NonFiniteInput, InvalidShape."""
        try:
            tips = np.array((tip_left_w, tip_right_w), dtype=float)
        except ValueError:  # ragged shapes (e.g. a 2-vector and a 3-vector)
            tips = None
        if tips is None or tips.shape != (2, 3):
            _vec3(tip_left_w, "tip_left_w")
            _vec3(tip_right_w, "tip_right_w")
        if not np.isfinite(tips).all():
            name = "tip_left_w" if not np.isfinite(tips[0]).all() else "tip_right_w"
            raise NonFiniteInput(name, tips.tolist())
        depth = _scalar(
            self.config.camera_depth_default_m if camera_depth_m is None else camera_depth_m,
            "camera_depth_m",
        )
        roll = (_scalar(roll_rad[0], "roll_rad[0]"), _scalar(roll_rad[1], "roll_rad[1]"))
        jaw = (_scalar(jaw_rad[0], "jaw_rad[0]"), _scalar(jaw_rad[1], "jaw_rad[1]"))
        T = self.platform_pose(view_dir_w, _scalar(view_roll_rad, "view_roll_rad"))
        R, p = T[:3, :3], T[:3, 3]
        q_cam = depth + self.camera_q_at_zero_depth_m
        lo, hi = self.camera_limits
        if not lo <= q_cam <= hi:
            raise JointLimitExceeded("camera_insertion", q_cam, lo, hi)
        # Instruments, both at once: tip in the platform frame relative to the RCM.
        v = (tips - p) @ R - self.rcm_p
        dist = np.sqrt((v * v).sum(axis=1))
        u = v / dist[:, None]
        angles = np.empty((2, 4))
        angles[:, 0] = np.arctan2(-u[:, 0], -u[:, 2])  # yaw
        angles[:, 1] = np.arcsin(u[:, 1])  # pitch (|u| = 1)
        angles[:, 2] = dist - self.tip_offset_m  # insertion
        angles[:, 3] = roll
        inside = (angles >= self.module_lower) & (angles <= self.module_upper)  # False for NaN
        if not inside.all():
            excess = np.where(
                inside, -np.inf, np.maximum(self.module_lower - angles, angles - self.module_upper)
            )
            s, j = np.unravel_index(int(np.argmax(np.nan_to_num(excess, nan=np.inf))), excess.shape)
            raise JointLimitExceeded(
                self.module_names[s][j],
                float(angles[s, j]),
                float(self.module_lower[s, j]),
                float(self.module_upper[s, j]),
            )
        for k, value in enumerate(jaw):
            if not self.jaw_limits[0] <= value <= self.jaw_limits[1]:
                raise JointLimitExceeded(f"jaw_{SIDES[k]}_1", value, *self.jaw_limits)
        legs = self.legs.ik(T, condition_limit=self.config.condition_limit)
        q = self._q0.copy()
        self.legs.write_q(q, T, legs)
        q[self.q_idx["camera_insertion"]] = q_cam
        q[self.q_idx_module] = angles
        q[self.jaw_idx[0]] = jaw[0]
        q[self.jaw_idx[1]] = jaw[1]
        targets = dict(zip(ACTIVE_JOINTS, q[self.q_idx_active].tolist(), strict=True))
        diag = RcmDiagnostics(legs.condition_number, self.port_margin_m, -T[:3, 2].copy(), dist)
        return RcmSolution(q, targets, T, diag)
