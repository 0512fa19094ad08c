"""The live view's drawing process: it owns the meshcat visualizer (and meshcat's server, its
own subprocess on 127.0.0.1) and draws the states the loop's process sends it.

Per draw: every pose in one message (a two-key meshcat animation holding that state; one
`set_transform` per node would be ~50 round trips to the server), colours, visibility, the
tissue and the status labels only when they changed (as properties and objects, so a browser
that connects later gets them from the server too).

Run as `python -m teleop.view.live_draw FD` (FD: its end of a socket pair; teleop.view.live
holds the other). Protocol (pickled messages): the first one in is ("config", ViewConfig,
faces or None, zmq_url or None); the process answers ("ready", web_url) or ("error", text),
then for each ("draw", state, events) ("done", seconds) or ("error", text); ("stop",) ends it
and meshcat's server (started here: teleop.view.meshcat_server, on 127.0.0.1 only).
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time

import numpy as np

from teleop.tick import TickState
from teleop.view.config import ViewConfig
from teleop.view.cue import CUE_RGB, cue_of
from teleop.view.mesh import check_faces, default_faces

__all__ = ["NICENESS", "LiveDrawer", "serve"]

NICENESS = 10
"""The drawing process (and meshcat's server, its child) run this much nicer than the loop."""


def _status_text(side: str, state: TickState, cfg: ViewConfig) -> str:
    inst = state.instruments[side]
    cue = cue_of(inst, cfg)
    shown = "withheld" if inst.withheld else f"{inst.force_est_n:.1f} N"
    warn = "  WARNING" if inst.warning else ""
    return f"{side}: {shown} ({cue.colour})  cmd {inst.haptic_cmd_n:.1f} N{warn}"


def _label_pose(row: int) -> np.ndarray:
    """Status labels: rows up and left of the view's target, as the default camera sees it."""
    from teleop.view.scene import VIEW_TARGET_M

    left = np.array([-0.8, -0.6, 0.0])  # the default camera's left, in the world
    T = np.diag([0.075, 0.075, 0.075, 1.0])
    T[:3, 3] = np.asarray(VIEW_TARGET_M) + 0.05 * left + np.array([0, 0, 0.055 - 0.011 * row])
    return T


class LiveDrawer:
    """Draws TickStates into a meshcat visualizer `vis` (the scene is built on first use)."""

    def __init__(self, vis: object, config: ViewConfig, faces: np.ndarray | None) -> None:
        self.vis, self.config = vis, config
        self._scene: object | None = None
        self._snapshot: object | None = None
        self._sent: dict[tuple[str, str], object] = {}
        if faces is not None:
            self._build(check_faces(faces, int(np.max(faces)) + 1))

    def _build(self, faces: np.ndarray) -> None:
        from teleop.view.scene import RunScene

        vis = self.vis
        self._scene = scene = RunScene(faces, self.config)
        scene.draw_static(vis)
        self._tissue_material = scene.tissue_material()
        for k, path in enumerate(("label/left", "label/right", "label/events")):
            vis[path].set_transform(_label_pose(k))  # type: ignore[index]

    def draw(self, state: TickState, events: list[tuple[float, str]]) -> None:
        import meshcat.geometry as mg

        from teleop.view.animation import PoseSnapshot
        from teleop.view.scene import SIDES, TISSUE
        from teleop.view.shapes import sprite_text

        vis, cfg = self.vis, self.config
        n = len(state.tissue_vertices_m)
        if self._scene is None:
            self._build(default_faces(n))
        scene = self._scene
        check_faces(scene.faces, n)  # type: ignore[attr-defined]
        frame = scene.frame(state, events_since_last=bool(events))  # type: ignore[attr-defined]
        if self._snapshot is None:
            self._snapshot = PoseSnapshot(tuple(frame.poses), vis.path.lower())  # type: ignore[attr-defined]
        socket = vis.window.zmq_socket  # type: ignore[attr-defined]
        socket.send_multipart([b"set_animation", b"", self._snapshot.pack(frame.poses)])  # type: ignore[attr-defined]
        socket.recv()
        sent = self._sent
        for path, colour in frame.colours.items():
            if sent.get(("colour", path)) != colour:
                vis[path].set_property("color", [*CUE_RGB[colour], 1.0])  # type: ignore[index]
                sent[("colour", path)] = colour
        for path, shown in frame.visible.items():
            if sent.get(("visible", path)) is not shown:
                vis[path].set_property("visible", bool(shown))  # type: ignore[index]
                sent[("visible", path)] = bool(shown)
        v = frame.tissue_vertices_m
        old = sent.get(("tissue", TISSUE))
        if old is None or float(np.abs(old - v).max()) > 2e-5:  # type: ignore[operator]
            vis[TISSUE].set_object(  # type: ignore[index]
                mg.TriangularMeshGeometry(v, scene.faces),  # type: ignore[attr-defined]
                self._tissue_material,
            )
            sent[("tissue", TISSUE)] = v
        texts = {f"label/{s}": _status_text(s, state, cfg) for s in SIDES}
        if events:
            t_e, text = events[-1]
            more = f" (+{len(events) - 1} more)" if len(events) > 1 else ""
            texts["label/events"] = f"{t_e:.2f} s: {text}{more}"
        for path, text in texts.items():
            if sent.get(("text", path)) != text:
                vis[path].set_object(sprite_text(text))  # type: ignore[index]
                sent[("text", path)] = text


def start_server() -> tuple[subprocess.Popen, str]:
    """meshcat's server on 127.0.0.1 (teleop.view.meshcat_server): the process, its zmq URL."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "teleop.view.meshcat_server"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        env=env,
        start_new_session=True,
    )
    line = proc.stdout.readline().decode().strip()  # type: ignore[union-attr]
    if not line.startswith("zmq_url="):
        proc.kill()
        raise RuntimeError(f"meshcat's server did not start (exit {proc.poll()})")
    proc.stdout.readline()  # type: ignore[union-attr]  (web_url: asked over zmq below)
    return proc, line.split("=", 1)[1]


def serve(conn: object) -> None:
    """The drawing process's main (see the module docstring for the protocol)."""
    server: subprocess.Popen | None = None

    def stop_server() -> None:
        if server is not None and server.poll() is None:
            server.kill()
            server.wait(timeout=10.0)

    def on_term(*_: object) -> None:
        stop_server()
        sys.exit(0)

    signal.signal(signal.SIGTERM, on_term)
    with contextlib.suppress(OSError):  # the loop first: the viewer gets the CPU it leaves
        os.nice(NICENESS)
    try:
        try:
            _, config, faces, zmq_url = conn.recv()  # type: ignore[attr-defined]
            import meshcat

            if zmq_url is None:
                server, zmq_url = start_server()
            with contextlib.redirect_stdout(None):  # meshcat prints its URL (the parent does)
                vis = meshcat.Visualizer(zmq_url=zmq_url)
            drawer = LiveDrawer(vis, config, faces)
        except Exception as exc:
            conn.send(("error", f"{type(exc).__name__}: {exc}"))  # type: ignore[attr-defined]
            return
        conn.send(("ready", str(vis.url())))  # type: ignore[attr-defined]
        failed = False
        while True:
            msg = conn.recv()  # type: ignore[attr-defined]
            if msg[0] == "stop":
                return
            if failed:
                continue
            t0 = time.perf_counter()
            try:
                drawer.draw(msg[1], msg[2])
            except Exception as exc:  # the run goes on without its viewer
                failed = True
                conn.send(("error", f"{type(exc).__name__}: {exc}"))  # type: ignore[attr-defined]
                continue
            conn.send(("done", time.perf_counter() - t0))  # type: ignore[attr-defined]
    except (EOFError, BrokenPipeError, KeyboardInterrupt):
        return
    finally:
        stop_server()


if __name__ == "__main__":
    from multiprocessing.connection import Connection

    serve(Connection(int(sys.argv[1])))
