"""Assumed PARA-SILSROB geometry (published dimensions are not available; see the URDF README).

Every number is in SI units and named with its unit. The URDF generator
(`robot.urdf_build`) writes the URDF from this dataclass; the kinematics read the geometry
back from the Pinocchio model, so the two can never disagree silently.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from robot.errors import InvalidGeometry

__all__ = ["LEG_COUNT", "SIDES", "ParaSilsrobGeometry"]

LEG_COUNT = 6
SIDES = ("left", "right")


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
    # Instrument modules: mechanical RCM below the platform centre, +-x offset (left = -x).
    rcm_offset_x_m: float = 0.008
    rcm_depth_m: float = 0.200  # = platform_height_nominal_m: RCMs sit in the incision plane
    yaw_limit_rad: float = math.radians(60.0)
    pitch_limit_rad: float = math.radians(45.0)
    insertion_max_m: float = 0.200
    roll_limit_rad: float = math.pi
    jaw_length_m: float = 0.012
    jaw_open_max_rad: float = math.radians(35.0)
    instrument_shaft_diameter_m: float = 0.005
    port_radius_m: float = 0.014  # 28 mm single port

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
        }
        for name, value in positive.items():
            if not (math.isfinite(value) and value > 0.0):
                raise InvalidGeometry(name, value, "must be finite and > 0")
        if len(self.anchor_azimuths_deg) != LEG_COUNT:
            raise InvalidGeometry("anchor_azimuths_deg", self.anchor_azimuths_deg, "needs 6 angles")
        if not self.rail_z_min_m < self.rail_z_max_m:
            raise InvalidGeometry("rail_z_min_m", self.rail_z_min_m, "must be < rail_z_max_m")
        reach = self.rcm_offset_x_m + self.instrument_shaft_diameter_m / 2.0
        if reach >= self.port_radius_m:
            raise InvalidGeometry(
                "port_radius_m",
                self.port_radius_m,
                f"must exceed RCM offset + shaft radius = {reach} m",
            )

    @property
    def rail_azimuths_deg(self) -> tuple[float, ...]:
        """Azimuth of each of the six rails, in leg order [deg]."""
        s = self.rail_pair_half_spread_deg
        a0, a1, a2 = self.rail_pair_azimuths_deg
        return (a0 - s, a0 + s, a1 - s, a1 + s, a2 - s, a2 + s)
