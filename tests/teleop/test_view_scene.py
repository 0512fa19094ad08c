"""The scene's pieces without a browser: tissue faces, poses and cues of a tick, the compact
animation, the offline window, and the demo's MuJoCo -> Pinocchio configuration."""

import numpy as np
import pinocchio as pin
import pytest

from teleop.view import InvalidViewOption, flex_faces, grid_faces
from teleop.view.animation import DISCRETE, RunAnimation, quaternions_xyzw
from teleop.view.demo import SyntheticRun, q_from_mujoco
from teleop.view.mesh import check_faces, vertex_normals
from teleop.view.scene import RunScene


@pytest.fixture(scope="module")
def sim_scene():
    from robot.sim.scene import build_scene

    return build_scene()


@pytest.fixture(scope="module")
def states():
    return list(SyntheticRun(seconds=1.0, control_rate_hz=20.0).ticks())


def test_default_faces_are_the_flex_triangles(sim_scene):
    from teleop.view.mesh import default_faces

    faces = flex_faces(sim_scene.model, sim_scene.tissue.flex_id)
    n = int(sim_scene.model.flex_vertnum[sim_scene.tissue.flex_id])
    np.testing.assert_array_equal(default_faces(n), faces)
    assert faces.max() == n - 1


def test_grid_faces_are_the_grid_shells_triangles():
    from robot.sim.tissue import TissueConfig, graded_axis_m, shell_mesh

    cfg = TissueConfig(mesh="grid")
    n = len(graded_axis_m(cfg)) ** 2
    np.testing.assert_array_equal(grid_faces(n), shell_mesh(cfg).elements)


def test_face_errors():
    with pytest.raises(InvalidViewOption, match="square grid"):
        grid_faces(10)
    with pytest.raises(InvalidViewOption, match="vertex count"):
        check_faces(np.array([[0, 1, 9]]), 4)
    with pytest.raises(InvalidViewOption, match=r"\(m, 3\)"):
        check_faces(np.zeros((2, 4), dtype=int), 4)


def test_normals_of_a_flat_grid_point_up():
    x = np.linspace(0, 1, 4)
    gx, gy = np.meshgrid(x, x, indexing="ij")
    v = np.stack([gx.ravel(), gy.ravel(), np.zeros(16)], axis=1)
    np.testing.assert_allclose(vertex_normals(v, grid_faces(16)), np.tile([0, 0, 1.0], (16, 1)))


def test_quaternions_match_pinocchio():
    rng = np.random.default_rng(0)
    R = np.stack([pin.SE3.Random().rotation for _ in range(20)])
    q = quaternions_xyzw(R)
    for Ri, qi in zip(R, q, strict=True):
        ref = pin.Quaternion(Ri).coeffs()  # x y z w
        assert min(np.abs(qi - ref).max(), np.abs(qi + ref).max()) < 1e-12
    assert rng is not None


def test_frame_places_robot_cue_and_frustum(states):
    scene = RunScene(grid_faces(len(states[0].tissue_vertices_m)))
    mid = states[len(states) // 2]
    f = scene.frame(mid)
    assert set(scene.robot_paths) <= set(f.poses)
    from robot.kinematics.frames import frame_pose

    np.testing.assert_allclose(f.poses["endoscope"], frame_pose(scene.robot, mid.q, "camera"))
    assert f.colours["cue/right/shaft/<object>"] == "red"  # the peak of the right force
    assert f.colours["cue/left/head/<object>"] == "green"
    assert f.visible["warning/right"] and not f.visible["warning/left"]
    tip = np.array(mid.instruments["right"].tip_pos_m)
    base = f.poses["cue/right"][:3, 3]
    assert np.linalg.norm(base - tip) == pytest.approx(scene.config.cue_offset_m)
    low = scene.frame(states[1])
    assert low.poses["cue/right/shaft"][2, 2] < f.poses["cue/right/shaft"][2, 2]


def test_frame_rejects_a_foreign_configuration(states):
    scene = RunScene(grid_faces(len(states[0].tissue_vertices_m)))
    with pytest.raises(InvalidViewOption, match="q shape"):
        scene.frame(states[0]._replace(q=np.zeros(3)))


def test_animation_tracks(states):
    scene = RunScene(grid_faces(len(states[0].tissue_vertices_m)))
    frames = [scene.frame(s) for s in states]
    first = frames[0].poses
    static = [p for p in first if all(np.array_equal(f.poses[p], first[p]) for f in frames)]
    assert "event" in static and "robot/visuals/base_0" in static
    anim = RunAnimation(frames, "/meshcat", tissue_t_s=[0.0, 0.5, 1.0], static=static)
    clips = anim.clips()
    for p in static:  # no pose tracks (a visibility track may remain)
        assert ".position" not in {t["name"] for t in clips.get(p, [])}
    names = {t["name"] for t in clips["cue/right/shaft"]}
    assert {".position", ".quaternion", ".scale"} <= names
    colour = next(t for t in clips["cue/right/shaft/<object>"] if t["name"] == ".material.color")
    assert colour["interpolation"] == DISCRETE
    # green -> yellow -> red -> yellow -> green: one key per change, stepped
    assert len(colour["times"].data) // 4 == 5
    assert len(clips["tissue/<object>"]) == 3
    lowered = anim.lower()
    assert all(c["path"].startswith("/meshcat/") for c in lowered)


def test_offline_static_html_is_self_contained():
    import meshcat
    import meshcat.geometry as mg

    from teleop.view.offline import OfflineWindow

    vis = meshcat.Visualizer(window=OfflineWindow())
    vis["box"].set_object(mg.Box([0.1, 0.1, 0.1]))
    html = vis.static_html()
    assert "MeshCat.Viewer" in html and "handle_command_bytearray" in html
    assert "http://" not in html.split("<script>")[0] and "<script src" not in html


def test_q_from_mujoco_inverts_qpos_from_pinocchio(sim_scene):
    from robot.kinematics.model import load_model
    from robot.sim.scene import qpos_from_pinocchio

    robot = load_model()
    q = sim_scene.home.q
    qpos = qpos_from_pinocchio(sim_scene.model, robot.model, q)
    np.testing.assert_allclose(q_from_mujoco(sim_scene.model, robot.model, qpos), q, atol=1e-12)


def test_demo_run_feeds_observers_states_of_the_simulation(tmp_path):
    from teleop.view import ReplayRecorder, load_replay
    from teleop.view.demo import DemoRun

    rec = ReplayRecorder(tmp_path)
    n = DemoRun(seconds=0.1, frame_size_px=32).run([rec])
    assert n == 10
    d = load_replay(tmp_path)
    from robot.kinematics.model import load_model

    assert d.tissue_vertices_m.shape[1] == d.tissue_faces.max() + 1
    assert d.q.shape[1] == load_model().model.nq
    assert len(d.frames_jpeg) >= 1  # the recorder got on_frame calls
    tip = d.series["right_tip_pos_m"][-1]
    from robot.geometry import SITE_CENTRE_W_M

    assert abs(tip[2] - SITE_CENTRE_W_M[2]) < 0.015  # the right tip near the press site
