"""The urdf/para_silsrob/ folder: files present, generated, complete, loadable everywhere."""

import tomllib
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from robot.urdf_build import URDF_DIR, build_loop_closures, build_urdf

URDF = URDF_DIR / "para_silsrob.urdf"
CLOSURES = URDF_DIR / "loop_closures.toml"
README = URDF_DIR / "README.md"


def test_folder_holds_urdf_loop_closures_and_readme():
    for path in (URDF, CLOSURES, README):
        assert path.is_file(), path
        assert path.stat().st_size > 200, path


def test_committed_files_equal_the_generator_output():
    assert URDF.read_text() == build_urdf()
    assert CLOSURES.read_text() == build_loop_closures()


def test_every_link_has_positive_mass_and_definite_inertia():
    root = ET.parse(URDF).getroot()
    links = [lk for lk in root.findall("link") if lk.get("name") != "world"]
    assert len(links) > 40
    for link in links:
        inertial = link.find("inertial")
        assert inertial is not None, link.get("name")
        assert float(inertial.find("mass").get("value")) > 0.0
        i = inertial.find("inertia").attrib
        inertia = np.array(
            [
                [float(i["ixx"]), float(i["ixy"]), float(i["ixz"])],
                [float(i["ixy"]), float(i["iyy"]), float(i["iyz"])],
                [float(i["ixz"]), float(i["iyz"]), float(i["izz"])],
            ]
        )
        assert np.linalg.eigvalsh(inertia).min() > 0.0, link.get("name")


def test_mujoco_extension_keeps_fixed_frames():
    root = ET.parse(URDF).getroot()
    compiler = root.find("mujoco/compiler")
    assert compiler.attrib == {
        "discardvisual": "false",
        "fusestatic": "false",
        "strippath": "false",
    }


def test_loop_closures_are_six_point_pairs_of_existing_links():
    doc = tomllib.loads(CLOSURES.read_text())
    links = {lk.get("name") for lk in ET.parse(URDF).getroot().findall("link")}
    assert len(doc["closure"]) == 6
    for c in doc["closure"]:
        assert c["type"] == "point"
        assert c["frame_a"].startswith("leg_end_") and c["frame_b"].startswith("anchor_")
        assert {c["frame_a"], c["frame_b"]} <= links


def test_readme_names_every_movable_joint_and_key_frame():
    text = README.read_text()
    root = ET.parse(URDF).getroot()
    for joint in root.findall("joint"):
        name = joint.get("name")
        # legs and sides are documented as patterns (rail_1 ... rail_6, yaw_left / yaw_right)
        generic = (
            name.replace("_right", "_left")
            .replace("_2", "_1")
            .replace("_3", "_1")
            .replace("_4", "_1")
            .replace("_5", "_1")
            .replace("_6", "_1")
        )
        pattern = (
            generic.replace("_1", "_i")
            if generic.startswith(("ujoint", "leg_end", "anchor"))
            else generic
        )
        assert name in text or generic in text or pattern in text, name
    for frame in (
        "camera",
        "rcm_left",
        "rcm_right",
        "tip_left",
        "tip_right",
        "platform",
        "leg_end_i",
        "anchor_i",
    ):
        assert f"`{frame}`" in text, frame


@pytest.mark.parametrize("loader", ["pinocchio", "yourdfpy", "mujoco"])
def test_urdf_loads(loader):
    if loader == "pinocchio":
        import pinocchio as pin

        model = pin.buildModelFromUrdf(str(URDF))
        assert (model.nq, model.nv) == (40, 39)
    elif loader == "yourdfpy":
        import yourdfpy

        urdf = yourdfpy.URDF.load(str(URDF))
        assert "tip_left" in urdf.link_map and "camera" in urdf.link_map
    else:
        import mujoco

        model = mujoco.MjModel.from_xml_path(str(URDF))
        names = {model.body(i).name for i in range(model.nbody)}
        assert {
            "camera",
            "tip_left",
            "tip_right",
            "rcm_left",
            "rcm_right",
            "anchor_1",
            "leg_end_6",
        } <= names
        assert model.nq == 40 and model.nv == 39
        # Every moving body has mass (MuJoCo refuses massless moving bodies).
        assert (model.body_mass[1:] > 0).all()


def test_the_proximal_shaft_passes_the_mechanical_rcm_by_construction(robot):
    """A property of the URDF's structure (the yaw/pitch axes meet at `rcm_*`, insertion runs
    along the proximal shaft), for any joint values: not a check of the IK, which
    `silsim rcm-check` measures from FK of the IK's joint values."""
    from robot.kinematics.frames import frame_poses, point_line_distance

    m = robot.model
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = robot.neutral()
        q[:3] = rng.uniform(-0.1, 0.1, 3)
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
        for j in range(2, m.njoints):
            i = m.joints[j].idx_q
            q[i] = rng.uniform(m.lowerPositionLimit[i], m.upperPositionLimit[i])
        poses = frame_poses(
            robot, q, ("rcm_left", "rcm_right", "insert_link_left", "insert_link_right")
        )
        for side in ("left", "right"):
            shaft = poses[f"insert_link_{side}"]
            rcm = poses[f"rcm_{side}"][:3, 3]
            assert point_line_distance(rcm, shaft[:3, 3], -shaft[:3, 2]) < 1e-12
