"""Writes the PARA-SILSROB URDF and its loop-closure list from `ParaSilsrobGeometry`.

The committed files in urdf/para_silsrob/ are this module's output (a test checks that they
match), so the URDF is reproducible: `python -m robot.urdf_build` rewrites them.
"""

from __future__ import annotations

import math
from pathlib import Path

from robot.geometry import LEG_COUNT, SIDES, ParaSilsrobGeometry

__all__ = [
    "CLOSURES_NAME",
    "URDF_DIR",
    "URDF_NAME",
    "build_loop_closures",
    "build_urdf",
    "write_files",
]

URDF_DIR = Path(__file__).resolve().parent.parent / "urdf" / "para_silsrob"
URDF_NAME = "para_silsrob.urdf"
CLOSURES_NAME = "loop_closures.toml"
FRAME_MASS_KG = 1e-4  # frame links: tiny, positive inertia so every library keeps them
FRAME_INERTIA = 1e-9


def _f(x: float) -> str:
    return f"{x:.12g}"


def _v(*xs: float) -> str:
    return " ".join(_f(x) for x in xs)


def _inertial(mass_kg: float, ixx: float, iyy: float, izz: float, com=(0.0, 0.0, 0.0)) -> str:
    return (
        f'    <inertial><origin xyz="{_v(*com)}" rpy="0 0 0"/><mass value="{_f(mass_kg)}"/>'
        f'<inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0" izz="{_f(izz)}"/>'
        "</inertial>\n"
    )


def _cyl_inertial(mass_kg: float, radius_m: float, length_m: float, com=(0.0, 0.0, 0.0)) -> str:
    i_perp = mass_kg * (3.0 * radius_m**2 + length_m**2) / 12.0
    return _inertial(mass_kg, i_perp, i_perp, 0.5 * mass_kg * radius_m**2, com)


def _box_inertial(mass_kg: float, sx: float, sy: float, sz: float, com=(0.0, 0.0, 0.0)) -> str:
    k = mass_kg / 12.0
    return _inertial(mass_kg, k * (sy**2 + sz**2), k * (sx**2 + sz**2), k * (sx**2 + sy**2), com)


def _geom(
    shape: str,
    xyz=(0.0, 0.0, 0.0),
    rpy=(0.0, 0.0, 0.0),
    material: str | None = None,
    collision: bool = True,
) -> str:
    mat = f'<material name="{material}"/>' if material else ""
    origin = f'<origin xyz="{_v(*xyz)}" rpy="{_v(*rpy)}"/>'
    out = f"    <visual>{origin}<geometry>{shape}</geometry>{mat}</visual>\n"
    if collision:
        out += f"    <collision>{origin}<geometry>{shape}</geometry></collision>\n"
    return out


def _cyl(radius_m: float, length_m: float) -> str:
    return f'<cylinder radius="{_f(radius_m)}" length="{_f(length_m)}"/>'


def _box(sx: float, sy: float, sz: float) -> str:
    return f'<box size="{_v(sx, sy, sz)}"/>'


def _link(name: str, body: str) -> str:
    return f'  <link name="{name}">\n{body}  </link>\n'


def _frame_link(name: str) -> str:
    i = FRAME_INERTIA
    return _link(name, _inertial(FRAME_MASS_KG, i, i, i))


def _joint(
    name: str,
    kind: str,
    parent: str,
    child: str,
    xyz=(0.0, 0.0, 0.0),
    rpy=(0.0, 0.0, 0.0),
    axis=None,
    limits=None,
    effort: float = 100.0,
    velocity: float = 1.0,
) -> str:
    out = (
        f'  <joint name="{name}" type="{kind}">\n    <parent link="{parent}"/>'
        f'<child link="{child}"/>\n    <origin xyz="{_v(*xyz)}" rpy="{_v(*rpy)}"/>\n'
    )
    if axis is not None:
        out += f'    <axis xyz="{_v(*axis)}"/>\n'
    if limits is not None:
        out += (
            f'    <limit lower="{_f(limits[0])}" upper="{_f(limits[1])}" '
            f'effort="{_f(effort)}" velocity="{_f(velocity)}"/>\n'
        )
    return out + "  </joint>\n"


MATERIALS = {
    "grey": "0.6 0.6 0.62 1",
    "dark": "0.2 0.2 0.22 1",
    "blue": "0.25 0.4 0.8 1",
    "steel": "0.8 0.8 0.82 1",
    "black": "0.05 0.05 0.05 1",
    "orange": "0.9 0.5 0.1 1",
}


def _platform_legs(g: ParaSilsrobGeometry) -> str:
    out = _link(
        "base",
        _cyl_inertial(5.0, g.rail_radius_m, 0.02, (0, 0, g.rail_z_max_m + 0.06))
        + "".join(
            _geom(
                _cyl(0.010, 0.50),
                (
                    g.rail_radius_m * math.cos(math.radians(a)),
                    g.rail_radius_m * math.sin(math.radians(a)),
                    0.5 * (g.rail_z_min_m + g.rail_z_max_m),
                ),
                material="grey",
                collision=False,
            )
            for a in g.rail_azimuths_deg
        ),
    )
    out += _joint("base_fixed", "fixed", "world", "base")
    t = g.platform_thickness_m
    plat = _cyl_inertial(1.5, g.platform_radius_m, t)
    plat += _geom(_cyl(g.platform_radius_m, t), material="blue", collision=False)
    for sx in (-1.0, 1.0):  # instrument module bases (visual)
        plat += _geom(
            _box(0.05, 0.06, 0.04), (sx * 0.06, 0.0, t / 2 + 0.02), material="dark", collision=False
        )
    plat += _geom(_cyl(0.015, 0.05), (0.0, 0.0, t / 2 + 0.025), material="dark", collision=False)
    out += _link("platform", plat)
    out += _joint(
        "platform_free", "floating", "world", "platform", xyz=(0.0, 0.0, 0.0)
    )  # identity origin: q_free = T_world_platform
    for i in range(LEG_COUNT):
        n = i + 1
        th = math.radians(g.rail_azimuths_deg[i])
        ph = math.radians(g.anchor_azimuths_deg[i])
        out += _link(
            f"slider_{n}",
            _box_inertial(0.2, 0.04, 0.04, 0.06)
            + _geom(_box(0.04, 0.04, 0.06), material="dark", collision=False),
        )
        out += _joint(
            f"rail_{n}",
            "prismatic",
            "world",
            f"slider_{n}",
            xyz=(g.rail_radius_m * math.cos(th), g.rail_radius_m * math.sin(th), 0.0),
            rpy=(0.0, 0.0, th),
            axis=(0, 0, 1),
            limits=(g.rail_z_min_m, g.rail_z_max_m),
            effort=500.0,
            velocity=0.2,
        )
        out += _link(
            f"ucross_{n}",
            _box_inertial(0.02, 0.02, 0.02, 0.02)
            + _geom('<sphere radius="0.012"/>', material="steel", collision=False),
        )
        lim = (-g.ujoint_limit_rad, g.ujoint_limit_rad)
        out += _joint(
            f"ujoint_{n}_a",
            "revolute",
            f"slider_{n}",
            f"ucross_{n}",
            axis=(1, 0, 0),
            limits=lim,
            effort=0.0,
            velocity=10.0,
        )
        half = g.leg_length_m / 2.0
        out += _link(
            f"leg_{n}",
            _cyl_inertial(0.25, 0.008, g.leg_length_m, (0, 0, -half))
            + _geom(_cyl(0.008, g.leg_length_m), (0, 0, -half), material="grey", collision=False)
            + _geom(
                '<sphere radius="0.012"/>',
                (0, 0, -g.leg_length_m),
                material="steel",
                collision=False,
            ),
        )
        out += _joint(
            f"ujoint_{n}_b",
            "revolute",
            f"ucross_{n}",
            f"leg_{n}",
            axis=(0, 1, 0),
            limits=lim,
            effort=0.0,
            velocity=10.0,
        )
        out += _frame_link(f"leg_end_{n}")
        out += _joint(
            f"leg_end_{n}_fixed",
            "fixed",
            f"leg_{n}",
            f"leg_end_{n}",
            xyz=(0.0, 0.0, -g.leg_length_m),
        )
        out += _frame_link(f"anchor_{n}")
        out += _joint(
            f"anchor_{n}_fixed",
            "fixed",
            "platform",
            f"anchor_{n}",
            xyz=(g.anchor_radius_m * math.cos(ph), g.anchor_radius_m * math.sin(ph), 0.0),
        )
    return out


def _camera(g: ParaSilsrobGeometry) -> str:
    r = g.camera_shaft_diameter_m / 2.0
    tip = g.camera_tip_offset_m
    length = tip + g.camera_shaft_above_platform_m  # shaft top above the platform at q = 0
    centre = (0.0, 0.0, -tip + length / 2.0)
    out = _link(
        "camera_shaft",
        _cyl_inertial(0.15, r, length, centre)
        + _geom(_cyl(r, length), centre, material="black")
        + _geom(_cyl(r * 0.8, 0.001), (0.0, 0.0, -tip), material="steel", collision=False),
    )
    out += _joint(
        "camera_insertion",
        "prismatic",
        "platform",
        "camera_shaft",
        axis=(0, 0, -1),
        limits=(0.0, g.camera_insertion_max_m),
        effort=50.0,
        velocity=0.05,
    )
    out += _frame_link("camera")
    out += _joint("camera_fixed", "fixed", "camera_shaft", "camera", xyz=(0.0, 0.0, -tip))
    return out


def _instrument(g: ParaSilsrobGeometry, side: str, sx: float) -> str:
    r = g.instrument_shaft_diameter_m / 2.0
    out = _frame_link(f"rcm_{side}")
    out += _joint(
        f"rcm_{side}_fixed",
        "fixed",
        "platform",
        f"rcm_{side}",
        xyz=(sx * g.rcm_offset_x_m, 0.0, -g.rcm_depth_m),
    )
    # The yaw and pitch links stand for the spherical linkage above the RCM: their mass sits
    # 100 mm up the shaft direction, where the real arcs would be.
    up = (0.0, 0.0, 0.10)
    out += _link(
        f"yaw_link_{side}",
        _box_inertial(0.20, 0.04, 0.04, 0.04, up)
        + _geom(
            _box(0.012, 0.03, 0.012),
            (0.0, 0.0, g.rcm_depth_m - 0.03),
            material="dark",
            collision=False,
        ),
    )
    out += _joint(
        f"yaw_{side}",
        "revolute",
        f"rcm_{side}",
        f"yaw_link_{side}",
        axis=(0, 1, 0),
        limits=(-g.yaw_limit_rad, g.yaw_limit_rad),
        effort=20.0,
        velocity=2.0,
    )
    out += _link(
        f"pitch_link_{side}",
        _box_inertial(0.15, 0.03, 0.03, 0.03, up)
        + _geom(
            _box(0.03, 0.012, 0.012),
            (0.0, 0.0, g.rcm_depth_m - 0.05),
            material="dark",
            collision=False,
        ),
    )
    out += _joint(
        f"pitch_{side}",
        "revolute",
        f"yaw_link_{side}",
        f"pitch_link_{side}",
        axis=(1, 0, 0),
        limits=(-g.pitch_limit_rad, g.pitch_limit_rad),
        effort=20.0,
        velocity=2.0,
    )
    # The proximal shaft rides on the insertion carriage: from the wrist (the carriage origin)
    # back up through the RCM to the module. yaw = pitch = 0 leaves it parallel to the camera.
    lp = g.proximal_shaft_length_m
    centre = (0.0, 0.0, lp / 2.0)
    out += _link(
        f"insert_link_{side}",
        _cyl_inertial(0.09, r, lp, centre) + _geom(_cyl(r, lp), centre, material="steel"),
    )
    out += _joint(
        f"insertion_{side}",
        "prismatic",
        f"pitch_link_{side}",
        f"insert_link_{side}",
        axis=(0, 0, -1),
        limits=(g.insertion_min_m, g.insertion_max_m),
        effort=50.0,
        velocity=0.1,
    )
    # The wrist bends the distal section in the module's x-z plane; positive = away from the
    # camera axis (left: towards -x, right: towards +x).
    out += _frame_link(f"wrist_link_{side}")
    out += _joint(
        f"wrist_{side}",
        "revolute",
        f"insert_link_{side}",
        f"wrist_link_{side}",
        axis=(0, -sx, 0),
        limits=(-g.wrist_limit_rad, g.wrist_limit_rad),
        effort=5.0,
        velocity=2.0,
    )
    ld = g.distal_shaft_length_m
    centre = (0.0, 0.0, ld / 2.0)
    out += _link(
        f"shaft_{side}",
        _cyl_inertial(0.01, r, ld, centre) + _geom(_cyl(r, ld), centre, material="steel"),
    )
    out += _joint(
        f"roll_{side}",
        "revolute",
        f"wrist_link_{side}",
        f"shaft_{side}",
        xyz=(0.0, 0.0, -ld),
        axis=(0, 0, -1),
        limits=(-g.roll_limit_rad, g.roll_limit_rad),
        effort=5.0,
        velocity=4.0,
    )
    jl = g.jaw_length_m
    for k, s in ((1, 1.0), (2, -1.0)):
        jaw = f"jaw_{side}_{k}"
        # A jaw plate of 4 x 1 x jl mm, 0.8 mm off the axis, hinged at the shaft end.
        out += _link(
            jaw,
            _box_inertial(0.002, 0.004, 0.001, jl, (0.0, s * 0.0008, -jl / 2))
            + _geom(_box(0.004, 0.001, jl), (0.0, s * 0.0008, -jl / 2), material="orange"),
        )
        out += _joint(
            jaw,
            "revolute",
            f"shaft_{side}",
            jaw,
            axis=(s, 0, 0),
            limits=(0.0, g.jaw_open_max_rad),
            effort=1.0,
            velocity=4.0,
        )
    out += _frame_link(f"tip_{side}")
    out += _joint(f"tip_{side}_fixed", "fixed", f"shaft_{side}", f"tip_{side}", xyz=(0, 0, -jl))
    return out


def build_urdf(g: ParaSilsrobGeometry | None = None) -> str:
    """The URDF text for geometry `g` (default: the assumed PARA-SILSROB geometry)."""
    g = g or ParaSilsrobGeometry()
    mats = "".join(
        f'  <material name="{k}"><color rgba="{v}"/></material>\n' for k, v in MATERIALS.items()
    )
    body = _platform_legs(g) + _camera(g)
    for side, sx in zip(SIDES, (-1.0, 1.0), strict=True):
        body += _instrument(g, side, sx)
    return (
        '<?xml version="1.0"?>\n<!-- Generated by robot/urdf_build.py from '
        "robot/geometry.py: edit those, then `python -m robot.urdf_build`. -->\n"
        '<robot name="para_silsrob">\n'
        '  <mujoco><compiler discardvisual="false" fusestatic="false" strippath="false"/>'
        "</mujoco>\n" + mats + '  <link name="world"/>\n' + body + "</robot>\n"
    )


def build_loop_closures() -> str:
    """The loop-closure list: each leg end meets its platform anchor at a spherical joint."""
    out = (
        "# Loop closures of para_silsrob.urdf (URDF cannot express loops).\n"
        "# Each pair of frames coincides in position: a spherical joint (point constraint,\n"
        "# 3 equations). DOF: 6 (platform) + 6 (rails) + 12 (U joints) - 6 x 3 = 6.\n"
    )
    for n in range(1, LEG_COUNT + 1):
        out += (
            f'\n[[closure]]\nname = "spherical_{n}"\ntype = "point"\n'
            f'frame_a = "leg_end_{n}"\nframe_b = "anchor_{n}"\n'
        )
    return out


def write_files(directory: Path = URDF_DIR) -> None:
    """Rewrite para_silsrob.urdf and loop_closures.toml in `directory`."""
    directory.mkdir(parents=True, exist_ok=True)
    (directory / URDF_NAME).write_text(build_urdf())
    (directory / CLOSURES_NAME).write_text(build_loop_closures())


if __name__ == "__main__":
    write_files()
