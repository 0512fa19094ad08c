"""Assumed PARA-SILSROB geometry (published dimensions are not available; see the URDF README).

Every dimension of the robot, the port and the target site is defined here, once, in SI units
and named with its unit. The URDF generator (`robot.urdf_build`) writes the URDF from
`ParaSilsrobGeometry`; the kinematics read the robot's dimensions back from the Pinocchio model
(and the shaft radii from the URDF's collision cylinders), so the two can never disagree
silently; the MuJoCo scene, the workspace and the scripted motions read the rest from here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from robot.errors import InvalidGeometry

__all__ = [
    "CAMERA_DEPTH_NOMINAL_M",
    "CAMERA_DEPTH_RANGE_M",
    "GEOMETRY",
    "LEG_COUNT",
    "SIDES",
    "SITE_CENTRE_W_M",
    "ParaSilsrobGeometry",
]

LEG_COUNT = 6
SIDES = ("left", "right")
SITE_CENTRE_W_M: tuple[float, float, float] = (0.0, 0.0, -0.125)
"""The target site (centre of the tissue patch and of the documented workspace box), world
frame [m]: 125 mm below the incision, on the axis the camera looks along at zero tilt."""
CAMERA_DEPTH_RANGE_M: tuple[float, float] = (0.005, 0.015)
"""Endoscope tip below the incision along the view axis, in the documented workspace [m]:
shallow, so that a distal section bent across the view axis passes in front of the lens."""
CAMERA_DEPTH_NOMINAL_M: float = 0.010
"""The default camera depth (IK default, home pose, scripted motions) [m]."""


@dataclass(frozen=True)
class ParaSilsrobGeometry:
    """Dimensions of the 6-PUS platform and modules [m, rad]. World origin at the incision, z up."""

    rail_radius_m: float = 0.350
    rail_pair_azimuths_deg: tuple[float, float, float] = (0.0, 120.0, 240.0)
    rail_pair_half_spread_deg: float = 12.0
    rail_z_min_m: float = 0.450
    rail_z_max_m: float = 0.850
    # Leg i joins rail i (in rail_azimuths_deg order) to anchor i: each rail goes to its nearest
    # anchor (-12 -> -45 deg, 12 -> 45 deg, ...), so the legs do not cross (condition number 4.2
    # at the nominal pose; pairing with the far anchors gives 2.3-2.5 but crosses the legs).
    anchor_radius_m: float = 0.150
    anchor_azimuths_deg: tuple[float, ...] = (-45.0, 45.0, 75.0, 165.0, 195.0, 285.0)
    leg_length_m: float = 0.600
    ujoint_limit_rad: float = math.radians(60.0)
    platform_height_nominal_m: float = 0.200  # platform centre above the incision, nominal
    platform_radius_m: float = 0.180
    platform_thickness_m: float = 0.020
    # Camera module: the shaft tip is camera_tip_offset_m + insertion below the platform centre.
    camera_tip_offset_m: float = 0.150
    camera_insertion_max_m: float = 0.150
    camera_shaft_diameter_m: float = 0.010
    camera_shaft_above_platform_m: float = 0.100  # shaft top above the platform centre at q = 0
    camera_fovy_deg: float = 90.0  # vertical field of view of the (square) endoscope image
    # Instrument modules: mechanical RCM below the platform centre, +-x offset (left = -x). At
    # the nominal pose the RCMs lie in the incision plane; a tilted view moves them off it by
    # up to rcm_offset_x_m * sin(tilt) (the platform pivots about the camera axis).
    rcm_offset_x_m: float = 0.011
    rcm_depth_m: float = 0.200  # = platform_height_nominal_m
    yaw_limit_rad: float = math.radians(60.0)
    pitch_limit_rad: float = math.radians(45.0)
    # Insertion: the wrist (the articulation of the distal section) from the RCM along the
    # shaft; at least insertion_min_m so the articulation is always past the port.
    insertion_min_m: float = 0.005
    insertion_max_m: float = 0.200
    # Articulated distal section (SILS triangulation): a one-axis wrist that bends the distal
    # section in the module's x-z plane (positive = away from the camera), then the roll of
    # the jaws about the distal axis. wrist_to_tip_m: wrist axis to the tool tip.
    wrist_to_tip_m: float = 0.095
    wrist_limit_rad: float = math.radians(60.0)
    roll_limit_rad: float = math.pi
    jaw_length_m: float = 0.012
    jaw_open_max_rad: float = math.radians(35.0)
    instrument_shaft_diameter_m: float = 0.005
    port_radius_m: float = 0.015  # 30 mm single port (multi-channel SILS port)

    def __post_init__(self) -> None:
        positive = {
            "rail_radius_m": self.rail_radius_m,
            "anchor_radius_m": self.anchor_radius_m,
            "leg_length_m": self.leg_length_m,
            "platform_height_nominal_m": self.platform_height_nominal_m,
            "camera_tip_offset_m": self.camera_tip_offset_m,
            "camera_insertion_max_m": self.camera_insertion_max_m,
            "rcm_depth_m": self.rcm_depth_m,
            "insertion_max_m": self.insertion_max_m,
            "jaw_length_m": self.jaw_length_m,
            "port_radius_m": self.port_radius_m,
            "camera_shaft_diameter_m": self.camera_shaft_diameter_m,
            "camera_shaft_above_platform_m": self.camera_shaft_above_platform_m,
            "instrument_shaft_diameter_m": self.instrument_shaft_diameter_m,
            "wrist_to_tip_m": self.wrist_to_tip_m,
            "wrist_limit_rad": self.wrist_limit_rad,
            "camera_fovy_deg": self.camera_fovy_deg,
        }
        for name, value in positive.items():
            if not (math.isfinite(value) and value > 0.0):
                raise InvalidGeometry(name, value, "must be finite and > 0")
        if len(self.anchor_azimuths_deg) != LEG_COUNT:
            raise InvalidGeometry("anchor_azimuths_deg", self.anchor_azimuths_deg, "needs 6 angles")
        if not self.rail_z_min_m < self.rail_z_max_m:
            raise InvalidGeometry("rail_z_min_m", self.rail_z_min_m, "must be < rail_z_max_m")
        reach = self.rcm_offset_x_m + self.instrument_shaft_radius_m
        if reach >= self.port_radius_m:
            raise InvalidGeometry(
                "port_radius_m",
                self.port_radius_m,
                f"must exceed RCM offset + shaft radius = {reach} m",
            )
        apart = self.camera_shaft_radius_m + self.instrument_shaft_radius_m
        if self.rcm_offset_x_m <= apart:
            raise InvalidGeometry(
                "rcm_offset_x_m",
                self.rcm_offset_x_m,
                f"must exceed camera + instrument shaft radii = {apart} m (they meet in the port)",
            )
        if not 0.0 <= self.insertion_min_m < self.insertion_max_m:
            raise InvalidGeometry(
                "insertion_min_m",
                self.insertion_min_m,
                "need 0 <= insertion_min_m < insertion_max_m",
            )
        if self.wrist_to_tip_m <= self.jaw_length_m:
            raise InvalidGeometry(
                "wrist_to_tip_m",
                self.wrist_to_tip_m,
                f"must exceed jaw_length_m={self.jaw_length_m}",
            )
        if not self.camera_fovy_deg < 180.0:
            raise InvalidGeometry(
                "camera_fovy_deg", self.camera_fovy_deg, "must be in (0, 180) deg"
            )
        if self.wrist_limit_rad >= math.pi / 2:
            raise InvalidGeometry("wrist_limit_rad", self.wrist_limit_rad, "must be in (0, pi/2)")

    @property
    def camera_shaft_radius_m(self) -> float:
        return self.camera_shaft_diameter_m / 2.0

    @property
    def instrument_shaft_radius_m(self) -> float:
        """Also the radius of the blunt tip (the closed jaws' rounded end) [m]."""
        return self.instrument_shaft_diameter_m / 2.0

    @property
    def proximal_shaft_length_m(self) -> float:
        """Instrument shaft from the wrist back to the module: at full insertion it still
        reaches the platform (rcm_depth_m above the RCM) [m]."""
        return self.insertion_max_m + self.rcm_depth_m

    @property
    def distal_shaft_length_m(self) -> float:
        """Distal section from the wrist axis to the jaw hinge [m]."""
        return self.wrist_to_tip_m - self.jaw_length_m

    @property
    def rail_azimuths_deg(self) -> tuple[float, ...]:
        """Azimuth of each of the six rails, in leg order [deg]."""
        s = self.rail_pair_half_spread_deg
        a0, a1, a2 = self.rail_pair_azimuths_deg
        return (a0 - s, a0 + s, a1 - s, a1 + s, a2 - s, a2 + s)


GEOMETRY = ParaSilsrobGeometry()
"""The assumed geometry the shipped URDF is generated from."""
