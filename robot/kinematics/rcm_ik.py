"""RCM-constrained IK: tool-tip targets + camera view direction -> every joint of the robot.

Closed form throughout, in plain floats (numpy's per-call overhead on 3-vectors was most of
a solve's time), no Pinocchio objects per call (the shaft-clearance check too, unless a
capsule sits off its link's axis: then one FK pass):
- the platform pivots about the incision (software RCM): its -z axis, the endoscope shaft, is
  the view direction and passes through the incision; the platform origin sits `standoff_m`
  (the RCM depth below the platform, read from the model) above the incision along it. The
  mechanical RCMs of the instruments (platform-fixed, `rcm_offset_x_m` either side of the
  camera axis) then lie in the plane through the incision perpendicular to the view axis: in
  the incision plane for a straight-down view, up to rcm_offset * sin(tilt) off it otherwise;
- the camera insertion sets the camera depth below the incision;
- each instrument: the IK keeps yaw at 0, so the proximal shaft stays in the plane
  x = +-rcm_offset of the platform (parallel to the endoscope, which it can then never meet,
  nor the other instrument's proximal shaft); pitch points that plane's shaft at the target,
  the wrist bends the distal section sideways (the lateral reach: the SILS triangulation),
  insertion sets the distance. Roll turns the jaws about the distal axis and moves no tip.
Tip targets are world points, so reorienting the camera re-solves the instruments and the
tips stay put. With `RcmIkConfig.min_shaft_clearance_m` set, a solution whose shafts would come
closer than that along their full length (the URDF's collision capsules) raises
ShaftCollision naming the pair and the gap.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import chain
from typing import NamedTuple

import numpy as np

from robot.errors import (
    InvalidGeometry,
    InvalidShape,
    JointLimitExceeded,
    MalformedUrdf,
    NonFiniteInput,
    TargetOutOfWorkspace,
)
from robot.geometry import CAMERA_DEPTH_NOMINAL_M, GEOMETRY, SIDES
from robot.kinematics.clearance import (
    PAIRS,
    ClearanceReport,
    _pair_table,
    _segment_distance,
    require_clearance,
    shaft_capsules,
    shaft_clearance,
)
from robot.kinematics.model import ACTIVE_JOINTS, MODULE_JOINTS, RobotModel, check_array
from robot.kinematics.platform import CONDITION_LIMIT, PlatformLegs

__all__ = ["RcmDiagnostics", "RcmIkConfig", "RcmIkSolver", "RcmSolution", "port_margin_m"]

_SIGN = (-1.0, 1.0)  # left = platform -x, right = +x (wrist > 0 bends outwards)


@dataclass(frozen=True)
class RcmIkConfig:
    """Solver settings [m, rad]. `min_shaft_clearance_m`: the smallest surface gap between any
    two shafts a solution may have, else `solve` raises ShaftCollision naming the pair (None,
    the default: no check; the teleop clamp judges collisions itself, per pair, with
    `shaft_clearance`; `silsim rcm-check` solves with `SHAFT_CLEARANCE_MIN_M`)."""

    port_radius_m: float = GEOMETRY.port_radius_m
    condition_limit: float = CONDITION_LIMIT
    camera_depth_default_m: float = CAMERA_DEPTH_NOMINAL_M
    min_shaft_clearance_m: float | None = None

    def __post_init__(self) -> None:
        for name in ("port_radius_m", "condition_limit"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InvalidGeometry(name, value, "must be finite and > 0")
        if not math.isfinite(self.camera_depth_default_m):
            raise InvalidGeometry(
                "camera_depth_default_m", self.camera_depth_default_m, "must be finite"
            )
        c = self.min_shaft_clearance_m
        if c is not None and not math.isfinite(c):
            raise InvalidGeometry("min_shaft_clearance_m", c, "must be finite or None")


class RcmDiagnostics(NamedTuple):
    """Figures of one solve (analytic; `silsim rcm-check` verifies them by FK)."""

    platform_condition_number: float
    port_margin_m: float
    """Port radius minus the farthest shaft edge from the port centre, in the incision plane
    (world z = 0), over the three shafts [m]."""
    view_dir_w: np.ndarray  # unit camera optical axis
    tip_distance_from_rcm_m: np.ndarray  # (2,) left, right [m]
    rcm_w: np.ndarray
    """(2, 3) the instrument RCMs in the world (left, right) [m]; their z is how far they sit
    off the incision plane."""
    clearance: ClearanceReport | None
    """Shaft gaps of the solution (None when the config disables the check) [m]."""


class RcmSolution(NamedTuple):
    """A full solve: Pinocchio configuration, actuator targets by joint name, platform pose."""

    q: np.ndarray  # (nq,) on the loop-closure manifold
    joint_targets: dict[str, float]  # every active joint -> value [m or rad]
    T_world_platform: np.ndarray  # (4, 4)
    diagnostics: RcmDiagnostics


def port_margin_m(
    points_w: np.ndarray, dirs_w: np.ndarray, radii_m: np.ndarray, port_radius_m: float
) -> float:
    """Port radius minus the farthest edge of any shaft where its axis crosses the incision
    plane (world z = 0) [m] (< 0: a shaft leaves the port). Shaft k: the line through
    points_w[k] along dirs_w[k], radius radii_m[k]; a shaft tilted by theta from the plane's
    normal cuts an ellipse of semi-major axis r / cos(theta)."""
    p = np.atleast_2d(np.asarray(points_w, dtype=float))
    u = np.atleast_2d(np.asarray(dirs_w, dtype=float))
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    lam = -p[:, 2] / u[:, 2]
    cross = p + lam[:, None] * u
    reach = np.hypot(cross[:, 0], cross[:, 1]) + np.asarray(radii_m) / np.abs(u[:, 2])
    return float(port_radius_m - reach.max())


def _vec3(value: object, name: str) -> np.ndarray:
    return check_array(value, name, (3,))


def _scalar(value: float, name: str) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise NonFiniteInput(name, value)
    return v


def _pair(value: object, name: str) -> tuple[float, float]:
    """(left, right) finite floats; InvalidShape for one number or another length."""
    try:
        left, right = value  # type: ignore[misc]
    except (TypeError, ValueError):
        raise InvalidShape(name, np.shape(value), (2,)) from None
    return _scalar(left, f"{name}[0]"), _scalar(right, f"{name}[1]")


def _axis(robot: RobotModel, jid: int) -> np.ndarray:
    """Motion axis of a one-dof joint in its own frame (linear part for prismatic joints)."""
    jm = robot.model.joints[jid]
    jd = jm.createData()
    jm.calc(jd, np.zeros(jm.nq))
    s6 = np.asarray(jd.S).ravel()
    return s6[3:] if np.abs(s6[3:]).max() > 0 else s6[:3]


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

        rcm_p, reach, roll_offset = [], [], []
        for sign, side in zip(_SIGN, SIDES, strict=True):
            ids = [robot.joint_id(f"{j}_{side}") for j in MODULE_JOINTS]
            need(
                [m.parents[j] for j in ids] == [pf, *ids[:4]],
                f"{side} module chain must be platform -> " + " -> ".join(MODULE_JOINTS),
            )
            yaw, pitch, ins, wrist, roll = ids
            axes = {
                yaw: (0, 1, 0),
                pitch: (1, 0, 0),
                ins: (0, 0, -1),
                wrist: (0, -sign, 0),
                roll: (0, 0, -1),
            }
            for j, axis in axes.items():
                need(
                    np.allclose(_axis(robot, j), axis),
                    f"joint {m.names[j]} must move along/about {axis}",
                )
            for j in (pitch, ins, wrist):
                need(
                    np.allclose(m.jointPlacements[j].translation, 0.0)
                    and np.allclose(m.jointPlacements[j].rotation, np.eye(3)),
                    f"joint {m.names[j]} must sit at its parent's origin (the RCM axes meet "
                    "there; the wrist is at the carriage origin)",
                )
            M_yaw, M_roll = m.jointPlacements[yaw], m.jointPlacements[roll]
            need(np.allclose(M_yaw.rotation, np.eye(3)), f"yaw_{side} frame must be unrotated")
            need(
                np.allclose(M_roll.rotation, np.eye(3))
                and np.allclose(M_roll.translation[:2], 0.0)
                and M_roll.translation[2] < 0,
                f"roll_{side} must sit on the distal axis below the wrist",
            )
            rcm = m.frames[robot.frame_id(f"rcm_{side}")]
            need(
                rcm.parentJoint == pf and np.allclose(rcm.placement.translation, M_yaw.translation),
                f"rcm_{side} must be on the platform at the yaw/pitch axes' intersection",
            )
            tip = m.frames[robot.frame_id(f"tip_{side}")]
            need(
                tip.parentJoint == roll and np.allclose(tip.placement.translation[:2], 0.0),
                f"tip_{side} must lie on the distal axis",
            )
            rcm_p.append(M_yaw.translation.copy())
            reach.append(float(-M_roll.translation[2] - tip.placement.translation[2]))
            roll_offset.append(M_roll.translation.copy())
        self.rcm_p = np.array(rcm_p)  # (2, 3) RCMs in the platform frame
        self.wrist_to_tip_m = tuple(reach)  # (left, right) wrist axis -> tip [m]
        self._roll_offset = np.array(roll_offset)  # (2, 3) roll joint from the wrist [m]
        need(
            np.allclose(self.rcm_p[:, 1], 0.0)
            and abs(self.rcm_p[0, 2] - self.rcm_p[1, 2]) < 1e-12
            and self.rcm_p[0, 0] < 0 < self.rcm_p[1, 0],
            "the RCMs must lie in one plane across the camera axis, left at -x, right at +x",
        )
        self._rcm_rows = tuple(tuple(row) for row in self.rcm_p.tolist())
        self.standoff_m = float(-self.rcm_p[0, 2])
        jc = robot.joint_id("camera_insertion")
        Mc = m.jointPlacements[jc]
        cam = m.frames[robot.frame_id("camera")]
        need(
            m.parents[jc] == pf
            and np.allclose(Mc.translation[:2], 0.0)
            and np.allclose(Mc.rotation, np.eye(3))
            and np.allclose(_axis(robot, jc), (0, 0, -1))
            and cam.parentJoint == jc
            and np.allclose(cam.placement.translation[:2], 0.0),
            "the camera shaft must run along the platform -z axis through its origin",
        )
        # camera tip z (platform) = Mc.z - offset - insertion; depth = -standoff - tip z
        self.camera_q_at_zero_depth_m = float(
            self.standoff_m + Mc.translation[2] + cam.placement.translation[2]
        )
        caps = shaft_capsules(robot)
        self.shaft_radius_m = {c.shaft: c.radius_m for c in caps}
        self._capsules = self._capsule_table(robot, caps, Mc.translation)
        self._capsule_pairs = _pair_table(caps)  # (pair index, capsule, capsule)
        if not np.allclose(self._roll_offset[:, :2], 0.0):
            self._capsules = None
        self.q_idx = {name: robot.q_index(name) for name in ACTIVE_JOINTS}
        self.q_idx_active = np.array([self.q_idx[n] for n in ACTIVE_JOINTS])
        self.q_idx_module = np.array(
            [[self.q_idx[f"{j}_{s}"] for j in MODULE_JOINTS] for s in SIDES]
        )
        iq = self.q_idx_module
        self.module_lower = m.lowerPositionLimit[iq]
        self.module_upper = m.upperPositionLimit[iq]
        self._module_limits = tuple(
            zip(self.module_lower.ravel().tolist(), self.module_upper.ravel().tolist(), strict=True)
        )
        self.module_names = [[f"{j}_{s}" for j in MODULE_JOINTS] for s in SIDES]
        ic = self.q_idx["camera_insertion"]
        self.camera_limits = (float(m.lowerPositionLimit[ic]), float(m.upperPositionLimit[ic]))
        self.jaw_idx = np.array([[self.q_idx[f"jaw_{s}_{k}"] for k in (1, 2)] for s in SIDES])
        self.jaw_limits = (
            float(m.lowerPositionLimit[self.jaw_idx[0, 0]]),
            float(m.upperPositionLimit[self.jaw_idx[0, 0]]),
        )
        self._q0 = robot.neutral()

    @staticmethod
    def _capsule_table(robot: RobotModel, caps, camera_joint_p: np.ndarray):
        """Per capsule (shaft, link kind, side index, z0, z1, radius) when every capsule lies
        on the z axis of a link whose pose the IK composes in closed form (camera_shaft,
        insert_link_*, shaft_*, each at its joint's origin); None otherwise (then `solve`
        uses FK)."""
        m = robot.model
        kinds = {"camera_shaft": ("camera", 0)}
        for k, side in enumerate(SIDES):
            kinds[f"insert_link_{side}"] = ("proximal", k)
            kinds[f"shaft_{side}"] = ("distal", k)
        if not np.allclose(camera_joint_p[:2], 0.0):
            return None
        out = []
        for c in caps:
            frame = m.frames[c.frame_id]
            on_axis = np.allclose(c.p0_local_m[:2], 0.0) and np.allclose(c.p1_local_m[:2], 0.0)
            if c.link not in kinds or not (
                on_axis
                and np.allclose(frame.placement.translation, 0.0)
                and np.allclose(frame.placement.rotation, np.eye(3))
            ):
                return None
            kind, k = kinds[c.link]
            z0, z1 = float(c.p0_local_m[2]), float(c.p1_local_m[2])
            if kind == "camera":
                z0, z1 = z0 + float(camera_joint_p[2]), z1 + float(camera_joint_p[2])
            out.append((c.shaft, kind, k, z0, z1, c.radius_m))
        return out

    def _clearance(
        self, pose_rows: list[list[float]], angle_rows: list[list[float]], q_cam: float
    ) -> ClearanceReport:
        """The shaft gaps of a solution in closed form, in plain floats (the same capsules
        and distances as `shaft_clearance`, without a Pinocchio FK pass). pose_rows: the top
        three rows of T_world_platform; angle_rows: `module_angles`' rows, as lists."""
        (r00, r01, r02, px), (r10, r11, r12, py), (r20, r21, r22, pz) = pose_rows
        axes = {
            ("camera", 0): ((px - q_cam * r02, py - q_cam * r12, pz - q_cam * r22), (r02, r12, r22))
        }
        for k, ((yaw, pitch, ins, wrist, _), (rx, ry, rz)) in enumerate(
            zip(angle_rows, self._rcm_rows, strict=True)
        ):
            cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
            # insert_link axes in the world: x = R (cy, 0, -sy), z = R (sy cp, -sp, cy cp)
            xx = (r00 * cy - r02 * sy, r10 * cy - r12 * sy, r20 * cy - r22 * sy)
            a, b, c = sy * cp, -sp, cy * cp
            zz = (
                r00 * a + r01 * b + r02 * c,
                r10 * a + r11 * b + r12 * c,
                r20 * a + r21 * b + r22 * c,
            )
            o = (
                r00 * rx + r01 * ry + r02 * rz + px - ins * zz[0],
                r10 * rx + r11 * ry + r12 * rz + py - ins * zz[1],
                r20 * rx + r21 * ry + r22 * rz + pz - ins * zz[2],
            )
            axes[("proximal", k)] = (o, zz)
            t = -_SIGN[k] * wrist  # the wrist turns about (0, -sign, 0): R_y(t)
            st, ct = math.sin(t), math.cos(t)
            zd = (st * xx[0] + ct * zz[0], st * xx[1] + ct * zz[1], st * xx[2] + ct * zz[2])
            ld = float(self._roll_offset[k, 2])  # roll joint on the distal axis (z <= 0)
            axes[("distal", k)] = ((o[0] + ld * zd[0], o[1] + ld * zd[1], o[2] + ld * zd[2]), zd)
        segs = []
        for _, kind, k, z0, z1, radius in self._capsules:
            (ox, oy, oz), (ax, ay, az) = axes[(kind, k)]
            segs.append(
                (
                    (ox + z0 * ax, oy + z0 * ay, oz + z0 * az),
                    (ox + z1 * ax, oy + z1 * ay, oz + z1 * az),
                    radius,
                )
            )
        gaps = [math.inf] * len(PAIRS)
        for pair, i, j in self._capsule_pairs:
            (a0, a1, ra), (b0, b1, rb) = segs[i], segs[j]
            gap = _segment_distance(a0, a1, b0, b1) - ra - rb
            if gap < gaps[pair]:
                gaps[pair] = gap
        return ClearanceReport(*gaps)

    def platform_pose(self, view_dir_w: np.ndarray, view_roll_rad: float = 0.0) -> np.ndarray:
        """T_world_platform whose -z axis is the unit view direction and whose camera axis
        passes through the incision (world origin); roll about the view axis [rad]."""
        d = _vec3(view_dir_w, "view_dir_w")
        dx, dy, dz = d.tolist()
        norm = math.sqrt(dx * dx + dy * dy + dz * dz)
        if norm < 1e-9:
            raise TargetOutOfWorkspace(
                "view_dir_w", d.tolist(), "must be a non-zero vector", 1e-9 - norm, unit="(norm)"
            )
        zx, zy, zz = -dx / norm, -dy / norm, -dz / norm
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
        roll = _scalar(view_roll_rad, "view_roll_rad")  # NaN gave a NaN pose
        c, s = math.cos(roll), math.sin(roll)
        h = self.standoff_m
        return np.array(
            [
                [c * x0[0] + s * y0[0], -s * x0[0] + c * y0[0], zx, h * zx],
                [c * x0[1] + s * y0[1], -s * x0[1] + c * y0[1], zy, h * zy],
                [c * x0[2] + s * y0[2], -s * x0[2] + c * y0[2], zz, h * zz],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )

    def module_angles(
        self, v_p: np.ndarray | Sequence[tuple[float, float, float]], roll: tuple[float, float]
    ) -> np.ndarray:
        """(2, 5) yaw, pitch, insertion, wrist, roll per side for tips at v_p (2 rows of 3), in
        the platform frame relative to each RCM [m, rad]. Yaw stays 0 (see the module doc);
        a wrist bend beyond +-90 deg (out of reach) comes back as |value| > pi/2."""
        rows = []
        for (vx, vy, vz), length, sign, roll_k in zip(
            v_p, self.wrist_to_tip_m, _SIGN, roll, strict=True
        ):
            sin_b = sign * vx / length
            if abs(sin_b) <= 1.0:
                wrist = math.asin(sin_b)
                cos_b = math.cos(wrist)
            else:  # out of reach: report a bend past 90 deg, the joint limit check names it
                wrist = math.copysign(math.pi / 2 + abs(sin_b) - 1.0, sin_b)
                cos_b = 0.0
            rows.append(
                (0.0, math.atan2(vy, -vz), math.hypot(vy, vz) - length * cos_b, wrist, roll_k)
            )
        return np.array(rows)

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
        ShaftCollision, NonFiniteInput, InvalidShape."""
        try:
            tips = np.array((tip_left_w, tip_right_w), dtype=float)
        except ValueError:  # ragged shapes (e.g. a 2-vector and a 3-vector)
            tips = None
        if tips is None or tips.shape != (2, 3):
            _vec3(tip_left_w, "tip_left_w")
            _vec3(tip_right_w, "tip_right_w")
        tip_rows = tips.tolist()  # plain floats from here: numpy's overhead on 3-vectors
        for name, row in zip(("tip_left_w", "tip_right_w"), tip_rows, strict=True):
            if not all(map(math.isfinite, row)):
                raise NonFiniteInput(name, tip_rows)
        depth = _scalar(
            self.config.camera_depth_default_m if camera_depth_m is None else camera_depth_m,
            "camera_depth_m",
        )
        roll = _pair(roll_rad, "roll_rad")
        jaw = _pair(jaw_rad, "jaw_rad")
        T = self.platform_pose(view_dir_w, view_roll_rad)  # which checks the roll
        pose_rows = T[:3].tolist()
        (r00, r01, r02, px), (r10, r11, r12, py), (r20, r21, r22, pz) = pose_rows
        q_cam = depth + self.camera_q_at_zero_depth_m
        lo, hi = self.camera_limits
        if not lo <= q_cam <= hi:
            raise JointLimitExceeded("camera_insertion", q_cam, lo, hi)
        # Instruments, both at once: tip in the platform frame relative to the RCM.
        v = []
        for (tx, ty, tz), (cx, cy, cz) in zip(tip_rows, self._rcm_rows, strict=True):
            dx, dy, dz = tx - px, ty - py, tz - pz  # R^T (tip - p) - rcm
            v.append(
                (
                    r00 * dx + r10 * dy + r20 * dz - cx,
                    r01 * dx + r11 * dy + r21 * dz - cy,
                    r02 * dx + r12 * dy + r22 * dz - cz,
                )
            )
        angles = self.module_angles(v, roll)
        angle_rows = angles.tolist()
        if not all(  # False for NaN
            lo <= a <= hi
            for a, (lo, hi) in zip(chain(*angle_rows), self._module_limits, strict=True)
        ):
            inside = (angles >= self.module_lower) & (angles <= self.module_upper)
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
        clearance = None
        if self.config.min_shaft_clearance_m is not None:
            if self._capsules is None:
                clearance = shaft_clearance(self.robot, q)
            else:
                clearance = self._clearance(pose_rows, angle_rows, q_cam)
            require_clearance(clearance, self.config.min_shaft_clearance_m)
        targets = dict(zip(ACTIVE_JOINTS, q[self.q_idx_active].tolist(), strict=True))
        # Port margin where each proximal shaft (yaw = 0: direction R_x(pitch) (0, 0, -1) in
        # the platform frame) crosses the incision plane; the camera axis passes the incision.
        r_ins, r_cam = self.shaft_radius_m["left"], self.shaft_radius_m["camera"]
        port = self.config.port_radius_m
        margin = port - r_cam / abs(r22)
        rcm_w = []
        for (cx, cy, cz), (_, pitch, *_) in zip(self._rcm_rows, angle_rows, strict=True):
            wx = r00 * cx + r01 * cy + r02 * cz + px
            wy = r10 * cx + r11 * cy + r12 * cz + py
            wz = r20 * cx + r21 * cy + r22 * cz + pz
            rcm_w.append((wx, wy, wz))
            sp, cp = math.sin(pitch), math.cos(pitch)
            ux, uy, uz = r01 * sp - r02 * cp, r11 * sp - r12 * cp, r21 * sp - r22 * cp
            lam = -wz / uz
            reach = math.hypot(wx + lam * ux, wy + lam * uy) + r_ins / abs(uz)
            margin = min(margin, port - reach)
        dist = np.array([math.sqrt(a * a + b * b + c * c) for a, b, c in v])
        diag = RcmDiagnostics(
            legs.condition_number, margin, -T[:3, 2], dist, np.array(rcm_w), clearance
        )
        return RcmSolution(q, targets, T, diag)
