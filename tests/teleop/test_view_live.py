"""The live view: meshcat served on loopback only, the loop's thread only copies a state now
and then, the drawing thread draws every pose in one message (checked against meshcat's own
lowering), and a browser that connects late sees the scene (headless Chromium, if present)."""

import numpy as np
import pytest

from robot.sim.tissue import TissueConfig, graded_axis_m
from teleop.view import LiveView, ViewConfig, ViewerUnavailable
from teleop.view.chromium import find_chromium, screenshot
from teleop.view.demo import SyntheticRun
from teleop.view.mesh import grid_faces

N_VERTS = len(graded_axis_m(TissueConfig())) ** 2  # the default shell's vertices


def _listening(port):
    """Local addresses listening on TCP `port` (Linux /proc/net/tcp)."""
    out = []
    for line in open("/proc/net/tcp").read().splitlines()[1:]:
        local, state = line.split()[1], line.split()[3]
        addr, p = local.split(":")
        if state == "0A" and int(p, 16) == port:
            out.append(".".join(str(int(addr[i : i + 2], 16)) for i in (6, 4, 2, 0)))
    return out


@pytest.fixture(scope="module")
def states():
    return list(SyntheticRun(seconds=1.0, control_rate_hz=50.0).ticks())


def test_pose_snapshot_packs_what_meshcat_would(states):
    import umsgpack
    from meshcat.commands import SetAnimation

    from teleop.view.animation import PoseSnapshot, RunAnimation
    from teleop.view.scene import RunScene

    scene = RunScene(grid_faces(N_VERTS))
    frame = scene.frame(states[10])._replace(colours={}, visible={})
    fast = PoseSnapshot(tuple(frame.poses), "/meshcat").pack(frame.poses)
    slow = SetAnimation(
        RunAnimation([frame._replace(t_s=0.0), frame._replace(t_s=1.0)], "/meshcat"),
        play=True,
    ).lower()
    a, b = umsgpack.unpackb(fast), umsgpack.unpackb(umsgpack.packb(slow))
    assert a["type"] == "set_animation" and len(a["animations"]) == len(frame.poses)
    by_path = {x["path"]: x["clip"]["tracks"] for x in b["animations"]}
    for anim in a["animations"]:
        want = {t["name"]: t for t in by_path[anim["path"]]}
        for t in anim["clip"]["tracks"]:
            got = np.frombuffer(t["values"].data, "<f4")
            ref = want[t["name"]]["values"].data if t["name"] in want else None
            if ref is None:  # meshcat's lowering leaves out a unit scale
                np.testing.assert_allclose(got, 1.0, atol=1e-6)
            else:
                np.testing.assert_allclose(got, np.frombuffer(ref, "<f4"), atol=1e-6)


def test_live_view_serves_on_loopback_and_draws(states, tmp_path):
    view = LiveView(faces=grid_faces(N_VERTS), config=ViewConfig(live_rate_hz=50.0))
    red_moment = states[: len(states) // 2 + 1]  # ends at the right force's peak: Red
    with view:
        assert view.web_url.startswith("http://127.0.0.1:")
        proc = view._proc
        port = int(view.web_url.split(":")[2].split("/")[0])
        listening = _listening(port)
        assert listening and set(listening) == {"127.0.0.1"}  # not on every interface
        for s in red_moment:
            view.on_tick(s)
        assert view.flush(30.0)
        img = None
        if find_chromium():  # a browser that connects now gets the scene from the server
            import cv2

            # a few seconds when it works; a try that hangs is killed at 30 s and retried
            png = screenshot(view.web_url, tmp_path / "live.png", size_px=(700, 500), timeout_s=30)
            img = cv2.imread(str(png))[:, :, ::-1].astype(int)
    assert proc.poll() is not None  # the drawing process (and with it the server) is gone
    stats = view.stats
    assert view.error is None
    assert stats.drawn >= 1 and stats.taken == stats.drawn  # every state sent was drawn
    assert stats.taken + stats.replaced <= len(red_moment) + 1  # at most one a tick (+ flush)
    if img is not None:
        r, g, b = img[..., 0], img[..., 1], img[..., 2]
        assert ((r > 150) & (g < 70) & (b < 70)).sum() > 200  # the right arrow, red


def test_a_bad_state_stops_the_view_not_the_run(states):
    with LiveView(faces=grid_faces(N_VERTS), config=ViewConfig(live_rate_hz=50.0)) as view:
        view.on_tick(states[0]._replace(q=np.zeros(3)))
    assert view.error is not None and "q shape" in view.error


def test_meshcat_missing_is_a_clear_error(monkeypatch):
    import builtins

    real = builtins.__import__

    def no_meshcat(name, *a, **k):
        if name == "meshcat":
            raise ImportError("no module named meshcat")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_meshcat)
    with pytest.raises(ViewerUnavailable, match="silsim\\[view\\]"):
        LiveView().connect()
