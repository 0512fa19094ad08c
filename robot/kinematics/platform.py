"""Parallel-platform kinematics: closed-form IK (pose -> rails + U angles) and Newton FK.

The leg geometry is read from the Pinocchio model (rail placements and axes, U-joint
offsets, leg-end and anchor frames), so the closed form agrees with the model by construction
and the Newton FK (on the Pinocchio loop-closure constraints) checks it independently.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from robot.errors import (
    InvalidArgument,
    JointLimitExceeded,
    MalformedUrdf,
    SingularConfiguration,
    TargetOutOfWorkspace,
)
from robot.geometry import LEG_COUNT
from robot.kinematics.loop_closure import project_to_constraints
from robot.kinematics.model import RobotModel, check_array, check_configuration

__all__ = [
    "PlatformFkResult",
    "PlatformIkResult",
    "PlatformLegs",
    "check_pose",
    "platform_fk",
]

CONDITION_LIMIT = 100.0  # scaled platform Jacobian; nominal pose is ~4.2


class PlatformIkResult(NamedTuple):
    """Closed-form IK of the platform at one pose."""

    rails_m: np.ndarray  # (6,) slider positions = rail joint values [m]
    ujoint_a_rad: np.ndarray  # (6,) first U angle [rad]
    ujoint_b_rad: np.ndarray  # (6,) second U angle [rad]
    leg_directions: np.ndarray  # (6, 3) unit vectors U centre -> anchor, world
    rail_jacobian: np.ndarray  # (6, 6) rail rates [m/s] from (v [m/s], omega [rad/s]) of the
    # platform origin, world axes
    condition_number: float  # of rail_jacobian with its angular columns x 1/anchor radius


class PlatformFkResult(NamedTuple):
    """Forward kinematics of the platform from its rail positions."""

    T_world_platform: np.ndarray  # (4, 4)
    q: np.ndarray  # full configuration on the closure manifold
    residual_m: float  # largest loop-closure distance [m]
    iterations: int


RIGID_TOLERANCE = 1e-5
"""How far R^T R may stray from the identity, and the last row from (0, 0, 0, 1): a pose
rounded to 6 decimals passes; an error of 1e-5 moves a leg end by ~1 um."""


def check_pose(T: np.ndarray, argument: str = "T_world_platform") -> np.ndarray:
    """A finite, rigid 4x4 homogeneous transform (orthonormal rotation, det +1, last row
    0 0 0 1); raises InvalidShape / NonFiniteInput / InvalidArgument. A scaled or sheared
    pose would give leg lengths for no pose the platform can take."""
    T = check_array(T, argument, (4, 4))
    (a, b, c, _), (d, e, f, _), (g, h, i, _), last = T.tolist()
    # columns' dot products, in plain floats (the IK's hot path)
    gram = (
        a * a + d * d + g * g - 1.0,
        b * b + e * e + h * h - 1.0,
        c * c + f * f + i * i - 1.0,
        a * b + d * e + g * h,
        a * c + d * f + g * i,
        b * c + e * f + h * i,
    )
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    off = max(map(abs, gram))
    row = max(abs(last[0]), abs(last[1]), abs(last[2]), abs(last[3] - 1.0))
    if not (off <= RIGID_TOLERANCE and det > 0.0 and row <= RIGID_TOLERANCE):
        raise InvalidArgument(
            argument,
            T.round(6).tolist(),
            f"a rigid transform: R^T R = I within {RIGID_TOLERANCE:g} (off by {off:.3g}), "
            f"det R = +1 (got {det:.3g}), last row 0 0 0 1 (got {last})",
        )
    return T


def _require(cond: bool, robot: RobotModel, reason: str) -> None:
    if not cond:
        raise MalformedUrdf(str(robot.urdf_path), f"closed-form platform IK: {reason}")


@dataclass(frozen=True, eq=False)
class PlatformLegs:
    """Leg geometry extracted once from the model; `ik` works leg by leg in plain floats."""

    robot: RobotModel
    rail_origin_w: np.ndarray  # (6, 3) rail joint origin [m]
    rail_axis_w: np.ndarray  # (6, 3) unit slide direction
    ucentre_offset_w: np.ndarray  # (6, 3) U centre from the slider origin, world [m]
    R_world_ua: np.ndarray  # (6, 3, 3) orientation of the first U-joint frame at zero
    anchor_p: np.ndarray  # (6, 3) anchor in the platform joint frame [m]
    M_world_platformjoint: np.ndarray  # (4, 4) placement of the floating joint
    leg_length_m: np.ndarray  # (6,)
    rail_limits_m: np.ndarray  # (6, 2)
    ua_limits_rad: np.ndarray  # (6, 2)
    ub_limits_rad: np.ndarray  # (6, 2)
    q_idx_rail: np.ndarray  # (6,) indices in q
    q_idx_ua: np.ndarray
    q_idx_ub: np.ndarray
    q_idx_platform: int
    anchor_radius_m: float

    @classmethod
    def from_model(cls, robot: RobotModel) -> PlatformLegs:
        m = robot.model
        _require(m.existJointName("platform_free"), robot, "no joint named platform_free")
        pf = robot.joint_id("platform_free")
        _require(
            m.joints[pf].shortname() == "JointModelFreeFlyer" and m.parents[pf] == 0,
            robot,
            "platform_free must be a floating joint on the world",
        )
        rows: dict[str, list] = {
            k: [] for k in ("o", "w", "c", "R", "A", "L", "lr", "la", "lb", "ir", "ia", "ib")
        }
        for n in range(1, LEG_COUNT + 1):
            jr, ja, jb = (
                robot.joint_id(f"rail_{n}"),
                robot.joint_id(f"ujoint_{n}_a"),
                robot.joint_id(f"ujoint_{n}_b"),
            )
            _require(
                m.parents[jr] == 0 and m.parents[ja] == jr and m.parents[jb] == ja,
                robot,
                f"leg {n} must be world -> rail_{n} -> ujoint_{n}_a -> ujoint_{n}_b",
            )
            kinds = (m.joints[jr].shortname(), m.joints[ja].shortname(), m.joints[jb].shortname())
            _require(
                kinds == ("JointModelPZ", "JointModelRX", "JointModelRY"),
                robot,
                f"leg {n} joints must be prismatic z, revolute x, revolute y; got {kinds}",
            )
            Mr, Ma, Mb = m.jointPlacements[jr], m.jointPlacements[ja], m.jointPlacements[jb]
            _require(
                np.allclose(Mb.translation, 0.0) and np.allclose(Mb.rotation, np.eye(3)),
                robot,
                f"ujoint_{n}_b must sit at ujoint_{n}_a (a true U joint)",
            )
            fe = m.frames[robot.frame_id(f"leg_end_{n}")]
            fa = m.frames[robot.frame_id(f"anchor_{n}")]
            _require(
                fe.parentJoint == jb and fa.parentJoint == pf,
                robot,
                f"leg_end_{n} must be on leg {n}, anchor_{n} on the platform",
            )
            length = float(-fe.placement.translation[2])
            _require(
                length > 0 and np.allclose(fe.placement.translation[:2], 0.0),
                robot,
                f"leg_end_{n} must lie on the leg's -z axis",
            )
            rows["o"].append(Mr.translation)
            rows["w"].append(Mr.rotation[:, 2])
            rows["c"].append(Mr.rotation @ Ma.translation)
            rows["R"].append(Mr.rotation @ Ma.rotation)
            rows["A"].append(fa.placement.translation)
            rows["L"].append(length)
            for key, j in (("lr", jr), ("la", ja), ("lb", jb)):
                iq = m.joints[j].idx_q
                rows[key].append((m.lowerPositionLimit[iq], m.upperPositionLimit[iq]))
            rows["ir"].append(m.joints[jr].idx_q)
            rows["ia"].append(m.joints[ja].idx_q)
            rows["ib"].append(m.joints[jb].idx_q)
        arr = {k: np.array(v, dtype=float) for k, v in rows.items()}
        anchor = arr["A"]
        return cls(
            robot,
            arr["o"],
            arr["w"],
            arr["c"],
            arr["R"],
            anchor,
            m.jointPlacements[pf].homogeneous,
            arr["L"],
            arr["lr"],
            arr["la"],
            arr["lb"],
            arr["ir"].astype(int),
            arr["ia"].astype(int),
            arr["ib"].astype(int),
            int(m.joints[pf].idx_q),
            float(np.sqrt((anchor[:, :2] ** 2).sum(axis=1)).mean()),
        )

    def __post_init__(self) -> None:
        # Derived constants for the hot path (frozen dataclass: set via object.__setattr__).
        object.__setattr__(self, "_leg_base_w", self.rail_origin_w + self.ucentre_offset_w)
        object.__setattr__(self, "_leg_length_sq", self.leg_length_m**2)
        object.__setattr__(self, "_inv_leg_length", 1.0 / self.leg_length_m)
        # Per leg, three tuples of Python floats for `ik` (numpy's per-call overhead on
        # (6, 3) arrays was half the IK's time): anchor, leg base, rail axis, length^2,
        # 1/length; R_world_ua row by row; the rail, U a and U b limits (lower, upper).
        legs = np.column_stack(
            (
                self.anchor_p,
                self._leg_base_w,
                self.rail_axis_w,
                self._leg_length_sq,
                self._inv_leg_length,
            )
        ).tolist()
        ua_frames = self.R_world_ua.reshape(LEG_COUNT, 9).tolist()
        per_leg_limits = np.column_stack(
            (self.rail_limits_m, self.ua_limits_rad, self.ub_limits_rad)
        ).tolist()
        object.__setattr__(
            self,
            "_per_leg",
            tuple(
                (tuple(a), tuple(b), tuple(c))
                for a, b, c in zip(legs, ua_frames, per_leg_limits, strict=True)
            ),
        )
        limits = np.stack((self.rail_limits_m, self.ua_limits_rad, self.ub_limits_rad))
        object.__setattr__(self, "_lower", limits[:, :, 0].copy())
        object.__setattr__(self, "_upper", limits[:, :, 1].copy())
        object.__setattr__(
            self, "_column_scale", np.array([1.0, 1.0, 1.0, *([1.0 / self.anchor_radius_m] * 3)])
        )
        object.__setattr__(
            self,
            "_joint_identity",
            bool(np.allclose(self.M_world_platformjoint, np.eye(4), atol=0.0)),
        )

    def joint_pose(self, T_world_platform: np.ndarray) -> np.ndarray:
        """Configuration pose of the floating joint for a platform pose (4x4)."""
        if self._joint_identity:
            return T_world_platform
        return np.linalg.solve(self.M_world_platformjoint, T_world_platform)

    def ik(
        self,
        T_world_platform: np.ndarray,
        *,
        check: bool = True,
        condition_limit: float = CONDITION_LIMIT,
    ) -> PlatformIkResult:
        """Closed-form IK [m, rad]. With `check`, raises JointLimitExceeded (rails first, then
        U joints: the largest excess) or SingularConfiguration (condition number above
        `condition_limit`; a leg square to its rail reads inf, its Jacobian row inf); always
        raises TargetOutOfWorkspace if a leg cannot reach, naming the leg farthest out."""
        T = check_pose(T_world_platform)
        (r00, r01, r02, px), (r10, r11, r12, py), (r20, r21, r22, pz) = T[:3].tolist()
        reach = []  # per leg: the anchor from the platform origin (r) and from the leg base
        # (d), d.w and the discriminant of |d - s w| = L (< 0: no rail position s reaches)
        for (ax, ay, az, bx, by, bz, wx, wy, wz, length_sq, _), _, _ in self._per_leg:
            rx = r00 * ax + r01 * ay + r02 * az
            ry = r10 * ax + r11 * ay + r12 * az
            rz = r20 * ax + r21 * ay + r22 * az
            dx, dy, dz = rx + px - bx, ry + py - by, rz + pz - bz
            dw = dx * wx + dy * wy + dz * wz
            reach.append(
                (rx, ry, rz, dx, dy, dz, dw, dw * dw - (dx * dx + dy * dy + dz * dz) + length_sq)
            )
        discs = [r[-1] for r in reach]
        if min(discs) < 0.0:  # the leg farthest out of reach, from these very numbers
            worst = discs.index(min(discs))
            self._raise_unreachable(worst, discs[worst], T)
        rails, ua, ub, legs, jac_rows = [], [], [], [], []
        inside = True  # every joint within its limits (False for NaN)
        singular = False  # a leg square to its rail: no finite rail rate moves the platform
        for (leg, ua_frame, limits), (rx, ry, rz, dx, dy, dz, dw, disc) in zip(
            self._per_leg, reach, strict=True
        ):
            _, _, _, _, _, _, wx, wy, wz, _, inv_length = leg
            rail = dw + math.sqrt(disc)
            lx = (dx - rail * wx) * inv_length  # unit leg, U centre -> anchor
            ly = (dy - rail * wy) * inv_length
            lz = (dz - rail * wz) * inv_length
            a00, a01, a02, a10, a11, a12, a20, a21, a22 = ua_frame
            l0 = a00 * lx + a10 * ly + a20 * lz  # R_world_ua^T leg
            l1 = a01 * lx + a11 * ly + a21 * lz
            l2 = a02 * lx + a12 * ly + a22 * lz
            # No clip: |l| = 1, and a NaN (U axis along the leg) fails the limit check below.
            b = math.asin(-l0) if -1.0 <= l0 <= 1.0 else math.nan
            a = math.atan2(l1, -l2)
            rail_lo, rail_hi, a_lo, a_hi, b_lo, b_hi = limits
            inside = (
                inside and rail_lo <= rail <= rail_hi and a_lo <= a <= a_hi and b_lo <= b <= b_hi
            )
            rails.append(rail)
            ua.append(a)
            ub.append(b)
            legs.append((lx, ly, lz))
            # Platform Jacobian: rail rate = l.(v + w x r) / (l.axis) (differentiating
            # |a - u| = L).
            along = lx * wx + ly * wy + lz * wz
            if along == 0.0:
                singular = True
                jac_rows.append((math.inf,) * 6)
                continue
            inv = 1.0 / along
            jac_rows.append(
                (
                    lx * inv,
                    ly * inv,
                    lz * inv,
                    (ry * lz - rz * ly) * inv,
                    (rz * lx - rx * lz) * inv,
                    (rx * ly - ry * lx) * inv,
                )
            )
        jac = np.array(jac_rows)
        # Angular columns x 1/anchor radius: a unit-free condition number.
        cond = math.inf
        if not singular:
            scaled = jac * self._column_scale
            ev = np.linalg.eigvalsh(scaled.T @ scaled)
            cond = float(np.sqrt(ev[-1] / ev[0])) if ev[0] > 0.0 else math.inf
        rails, ua, ub = np.array(rails), np.array(ua), np.array(ub)
        if check:
            if not inside:
                values = np.stack((rails, ua, ub))
                self._raise_limit(values, (values >= self._lower) & (values <= self._upper))
            if not cond <= condition_limit:
                raise SingularConfiguration("platform Jacobian", cond, condition_limit)
        return PlatformIkResult(rails, ua, ub, np.array(legs), jac, cond)

    def _raise_unreachable(self, leg: int, disc: float, T: np.ndarray) -> None:
        """TargetOutOfWorkspace for leg index `leg`, out of reach by its discriminant `disc`
        (< 0) at pose T."""
        horiz = math.sqrt(float(self._leg_length_sq[leg]) - disc)  # from the rail line
        raise TargetOutOfWorkspace(
            "T_world_platform",
            T[:3, 3].round(6).tolist(),
            f"leg {leg + 1} cannot reach anchor_{leg + 1} (distance "
            f"{horiz:.6g} m from its rail > leg length)",
            horiz - float(self.leg_length_m[leg]),
        )

    def _raise_limit(self, values: np.ndarray, inside: np.ndarray) -> None:
        """JointLimitExceeded for the first kind (rails, then U a, U b) out of its limits,
        naming its leg with the largest excess."""
        kind = int(np.argmin(inside.all(axis=1)))
        excess = np.maximum(self._lower[kind] - values[kind], values[kind] - self._upper[kind])
        i = int(np.argmax(np.where(np.isnan(excess), np.inf, excess)))
        label = ("rail_{}", "ujoint_{}_a", "ujoint_{}_b")[kind].format(i + 1)
        raise JointLimitExceeded(
            label, float(values[kind, i]), float(self._lower[kind, i]), float(self._upper[kind, i])
        )

    def write_q(self, q: np.ndarray, T_world_platform: np.ndarray, sol: PlatformIkResult) -> None:
        """Write the platform pose and the leg joints of `sol` into q (in place)."""
        q[self.q_idx_platform : self.q_idx_platform + 7] = pose_to_xyzquat(
            self.joint_pose(T_world_platform)
        )
        q[self.q_idx_rail] = sol.rails_m
        q[self.q_idx_ua] = sol.ujoint_a_rad
        q[self.q_idx_ub] = sol.ujoint_b_rad


def pose_to_xyzquat(T: np.ndarray) -> np.ndarray:
    """[x y z qx qy qz qw] of a 4x4 transform (Pinocchio free-flyer order), no pin objects."""
    R = T[:3, :3].tolist()  # Python floats: faster than numpy scalars for a 3x3
    tr = R[0][0] + R[1][1] + R[2][2]
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        quat = [(R[2][1] - R[1][2]) / s, (R[0][2] - R[2][0]) / s, (R[1][0] - R[0][1]) / s, 0.25 * s]
    else:
        k = max(range(3), key=lambda n: R[n][n])
        i, j = (k + 1) % 3, (k + 2) % 3
        s = 2.0 * math.sqrt(1.0 + R[k][k] - R[i][i] - R[j][j])
        quat = [0.0, 0.0, 0.0, (R[j][i] - R[i][j]) / s]
        quat[k] = 0.25 * s
        quat[i] = (R[i][k] + R[k][i]) / s
        quat[j] = (R[j][k] + R[k][j]) / s
    return np.array([T[0, 3], T[1, 3], T[2, 3], *quat])


def platform_fk(
    legs: PlatformLegs,
    rails_m: np.ndarray,
    q_guess: np.ndarray | None = None,
    *,
    tolerance_m: float = 1e-13,
    max_iterations: int = 30,
) -> PlatformFkResult:
    """Platform pose from the six rail positions [m]: Newton on the Pinocchio loop closures.

    The rails are held; the platform pose and the U angles are solved. The start is `q_guess`
    (default: the nominal pose, 200 mm above the incision).
    """
    robot = legs.robot
    rails = check_array(rails_m, "rails_m", (LEG_COUNT,))
    excess = np.maximum(legs.rail_limits_m[:, 0] - rails, rails - legs.rail_limits_m[:, 1])
    if (excess > 0).any():
        i = int(np.argmax(excess))
        raise JointLimitExceeded(f"rail_{i + 1}", float(rails[i]), *legs.rail_limits_m[i])
    if q_guess is None:
        T0 = np.eye(4)
        T0[2, 3] = 0.2
        q_guess = robot.neutral()
        legs.write_q(q_guess, T0, legs.ik(T0, check=False))
    q = check_configuration(robot, q_guess, "q_guess").copy()
    q[legs.q_idx_rail] = rails
    fixed = tuple(f"rail_{n}" for n in range(1, LEG_COUNT + 1))
    res = project_to_constraints(
        robot, q, tolerance_m=tolerance_m, max_iterations=max_iterations, fixed_joints=fixed
    )
    xyzquat = res.q[legs.q_idx_platform : legs.q_idx_platform + 7]
    T = legs.M_world_platformjoint @ pin.XYZQUATToSE3(xyzquat).homogeneous
    return PlatformFkResult(T, res.q, res.residual_m, res.iterations)
