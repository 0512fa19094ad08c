"""The tissue renders watertight (no background through it) at every size and pose, through
one skin that follows the flex."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from robot.errors import RobotError
from robot.kinematics.workspace import Workspace
from robot.sim.look import TissueLook, load_look
from robot.sim.render import ENDOSCOPE_HIDDEN_GROUP, EndoscopeRenderer
from robot.sim.scene import SceneConfig, SceneModel, build_scene, qpos_from_pinocchio
from robot.sim.tissue import TissueConfig, shell_mesh
from robot.sim.tissue_skin import skin_layout
from robot.sim.visual_metrics import crack_count

SIZES = (128, 384, 640)


@pytest.fixture(scope="module")
def scene() -> SceneModel:
    return build_scene()


@pytest.fixture(scope="module")
def reference() -> SceneModel:
    return build_scene(SceneConfig(look=load_look("reference")))


def _poses(robot, solver, n: int) -> list[np.ndarray]:
    """Pinocchio configurations over the documented workspace (both tips anywhere in its box,
    every view direction in the cone, camera depth and roll); requests the IK refuses are
    skipped. Tips below the surface draw inside the tissue: no background either way."""
    s = Workspace().sample(np.random.default_rng(1), 4 * n)
    out = []
    for k in range(len(s)):
        try:
            sol = solver.solve(
                s.tip_left_w[k],
                s.tip_right_w[k],
                s.view_dir_w[k],
                camera_depth_m=float(s.camera_depth_m[k]),
                view_roll_rad=float(s.view_roll_rad[k]),
            )
        except RobotError:
            continue
        out.append(sol.q)
        if len(out) == n:
            break
    assert len(out) == n
    return out


_DENT_CENTRE_M = np.array([0.003, -0.003])
"""Where the synthetic dent is, in the shell's plane (the press site) [m]."""


def _dent_depth(xy_m: np.ndarray, depth_m: float, sigma_m: float = 0.004) -> float:
    """The synthetic dent's height at a point of the shell's plane [m] (<= 0)."""
    r2 = float(np.sum((np.asarray(xy_m) - _DENT_CENTRE_M) ** 2))
    return -depth_m * float(np.exp(-r2 / (2 * sigma_m**2)))


def _dent(scene: SceneModel, data: mujoco.MjData, depth_m: float) -> None:
    """Push the shell's free vertices down in a Gaussian dent at the press site (no physics;
    the shell body is unrotated in the scene, so its plane is world x, y about its centre)."""
    m, t = scene.model, scene.tissue
    mesh = shell_mesh(scene.config.tissue)
    for jid in t.joint_ids:
        if abs(m.jnt_axis[jid][2]) < 0.9:
            continue  # only the slide along the shell's normal
        v = int(np.flatnonzero(t.vert_body == m.jnt_bodyid[jid])[0])
        data.qpos[m.jnt_qposadr[jid]] = _dent_depth(mesh.points_m[v], depth_m)
    mujoco.mj_forward(m, data)


def _cracks(scene: SceneModel, renderer: EndoscopeRenderer, data: mujoco.MjData):
    cfg = scene.config
    return crack_count(
        renderer,
        data,
        "endoscope",
        scene.tissue.body_id,
        cfg.wall_half_width_m,
        cfg.tissue.radius_m,
    )


def test_skin_is_watertight_at_every_size_and_pose(scene, robot, solver) -> None:
    m = scene.model
    d = mujoco.MjData(m)
    poses = _poses(robot, solver, 5)
    for size in SIZES:
        with EndoscopeRenderer(m, size) as r:
            for k, q in enumerate(poses):
                d.qpos[:] = qpos_from_pinocchio(m, robot.model, q)
                mujoco.mj_forward(m, d)
                if k % 2:
                    _dent(scene, d, 0.007)  # deformed as by a 4-5 N press
                c = _cracks(scene, r, d)
                assert c.outline_px > 0.5 * size * size, (size, k)
                assert c.cracks == 0, (size, k, c)


def test_the_crack_count_finds_the_old_renderers_seam(reference, robot, solver) -> None:
    # The flex's faces met the wall mesh with other vertex spacings: background showed through.
    m = reference.model
    d = mujoco.MjData(m)
    found = 0
    with EndoscopeRenderer(m, 384) as r:
        for q in _poses(robot, solver, 12):
            d.qpos[:] = qpos_from_pinocchio(m, robot.model, q)
            mujoco.mj_forward(m, d)
            found += _cracks(reference, r, d).cracks
    assert found > 0


def test_skin_vertices_follow_the_flex(scene) -> None:
    m = scene.model
    d = mujoco.MjData(m)
    d.qpos[:] = scene.qpos_home
    mujoco.mj_forward(m, d)
    _dent(scene, d, 0.006)
    scn = mujoco.MjvScene(m, 2000)
    mujoco.mjv_updateScene(
        m, d, mujoco.MjvOption(), None, mujoco.MjvCamera(), mujoco.mjtCatBit.mjCAT_ALL, scn
    )
    cfg = scene.config.tissue
    adr, num = m.skin_vertadr[0], m.skin_vertnum[0]
    skin = scn.skinvert.reshape(-1, 3)[adr : adr + num].astype(float)
    normal = scn.skinnormal.reshape(-1, 3)[adr : adr + num].astype(float)
    layout = skin_layout(cfg, scene.config.look, lambda v: True, scene.config.wall_half_width_m)
    mesh = shell_mesh(cfg)
    flex = scene.tissue.vertices_w(d)
    on_node = 0
    for v, p in enumerate(mesh.points_m):  # a skin vertex on a shell vertex: it, inflated by r
        hit = np.flatnonzero(np.all(np.abs(layout.vertices_m[:, :2] - p) < 1e-9, axis=1))
        if len(hit):
            expect = flex[v] + cfg.radius_m * normal[hit[0]]
            assert np.linalg.norm(skin[hit[0]] - expect) < 2e-6  # float32 skin buffers
            on_node += 1
    fine = np.all(np.abs(mesh.points_m) <= cfg.fine_half_width_m + 1e-9, axis=1).sum()
    assert on_node >= fine  # at least the fine zone (all of them for the grid layout)
    # Between the vertices the skin follows the dent (here a known Gaussian) more closely than
    # the flex's flat faces do (which is what the old renderer drew).
    shell = np.all(np.abs(layout.vertices_m[:, :2]) < cfg.half_width_m - 1e-9, axis=1)
    R = d.xmat[scene.tissue.body_id].reshape(3, 3)
    origin = d.xpos[scene.tissue.body_id]
    local = (flex - origin) @ R
    tri = mesh.points_m[mesh.elements]
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    err_skin, err_faces = [], []
    for k in np.flatnonzero(shell):
        q = layout.vertices_m[k, :2]
        l1 = ((q[0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (q[1] - a[:, 1]) * (c[:, 0] - a[:, 0])) / det
        l2 = ((b[:, 0] - a[:, 0]) * (q[1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (q[0] - a[:, 0])) / det
        t = int(np.argmax(np.minimum(np.minimum(1 - l1 - l2, l1), l2)))
        bary = np.array([1 - l1[t] - l2[t], l1[t], l2[t]])
        z_faces = bary @ local[mesh.elements[t], 2]
        z_skin = ((skin[k] - origin) @ R)[2] - cfg.radius_m * (normal[k] @ R)[2]
        z_true = _dent_depth(q, 0.006)
        err_skin.append(abs(z_skin - z_true))
        err_faces.append(abs(z_faces - z_true))
    assert max(err_skin) < 0.5 * max(err_faces), (max(err_skin), max(err_faces))
    assert max(err_skin) < 0.0005
    moved = np.linalg.norm(flex - scene.tissue.rest_vertices_w(d), axis=1).max()
    assert moved > 0.005  # the dent was there


def test_skin_layout_is_one_consistent_surface() -> None:
    cfg = TissueConfig(texture_half_width_m=0.10)
    look = load_look("endoscope")
    lay = skin_layout(cfg, look, lambda v: True, 0.10)
    p = lay.vertices_m[lay.faces]
    cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2]
    assert (cross > 0).all()  # every face counter-clockwise from +z (towards the lens)
    area = 0.5 * cross.sum()
    assert area == pytest.approx(0.2**2, rel=1e-9)  # the whole 200 mm square, no hole/overlap
    # Every edge is shared by two faces, except the outer square's.
    edges: dict[tuple[int, int], int] = {}
    for f in lay.faces:
        for a, b in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0])):
            key = (min(a, b), max(a, b))
            edges[key] = edges.get(key, 0) + 1
    border = [k for k, c in edges.items() if c == 1]
    assert max(edges.values()) == 2
    xy = lay.vertices_m[np.array(border)][:, :, :2]
    assert np.all(np.isclose(np.abs(xy), 0.10).any(axis=2))  # only the outer edge is open
    assert len(np.unique(lay.faces)) == len(lay.vertices_m)  # no stray vertex
    weights = np.zeros(len(lay.vertices_m))
    for bone in lay.bones:
        np.add.at(weights, bone.vertex_ids, bone.weights)
    assert np.allclose(weights, 1.0)


def test_hiding_what_the_lens_cannot_see_changes_no_pixel(robot) -> None:
    from dataclasses import replace

    look = load_look("endoscope")
    culled = build_scene(SceneConfig(look=look))
    full = build_scene(SceneConfig(look=replace(look, cull_above_lens=False)))
    assert (culled.model.geom_group == ENDOSCOPE_HIDDEN_GROUP).sum() > 20
    images = []
    for sc in (culled, full):
        d = mujoco.MjData(sc.model)
        d.qpos[:] = sc.qpos_home
        mujoco.mj_forward(sc.model, d)
        with EndoscopeRenderer(sc.model, 128) as r:
            images.append(r.render(d, "endoscope").image)
    assert np.array_equal(images[0], images[1])


def test_look_errors() -> None:
    from robot.errors import InvalidSimOption

    with pytest.raises(InvalidSimOption, match="endoscope"):
        load_look("nope")
    with pytest.raises(InvalidSimOption, match="surface"):
        TissueLook(surface="mesh")
    with pytest.raises(InvalidSimOption, match="detail_cell_m"):
        TissueLook(detail_cell_m=0.0)
    with pytest.raises(InvalidSimOption, match="surround_half_width_m"):
        skin_layout(TissueConfig(), TissueLook(), lambda v: True, 0.031)
