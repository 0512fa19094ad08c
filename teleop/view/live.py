"""The live view: a TickObserver that shows the run in meshcat while it runs, served on
loopback only (meshcat's zmq and web servers bound to 127.0.0.1).

    with LiveView(faces=flex_faces(sim.model)) as view:   # connect(): starts the server
        print(view.web_url)                              # http://127.0.0.1:7000/static/
        loop.run(observers=[view])

The loop's thread only copies the state and hands it over at most `live_rate_hz` times per
wall-clock second (and the last one at the end); a worker thread draws it: every pose as one
message (a two-key meshcat animation of that state), colours, visibility, the tissue and the
status labels only when they changed. When the worker is still busy the newer state replaces
the waiting one (the loop never waits for the viewer); events of skipped ticks are kept for
the next drawn one.
"""

from __future__ import annotations

import contextlib
import sys
import threading
import time
from typing import NamedTuple

import numpy as np

from teleop.tick import TickState
from teleop.view.config import ViewConfig
from teleop.view.cue import cue_of
from teleop.view.errors import ViewerUnavailable
from teleop.view.mesh import check_faces, grid_faces

__all__ = ["LiveStats", "LiveView"]


class LiveStats(NamedTuple):
    """What the live view did: states taken from the loop, drawn, replaced before drawing."""

    taken: int
    drawn: int
    replaced: int
    draw_s_total: float
    on_tick_s_total: float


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


class LiveView:
    """Serves the run's scene on 127.0.0.1 and redraws it as the loop goes."""

    def __init__(
        self,
        faces: np.ndarray | None = None,
        config: ViewConfig | None = None,
        zmq_url: str | None = None,
    ) -> None:
        self.config = config or ViewConfig()
        self._faces = faces
        self._zmq_url = zmq_url
        self._vis: object | None = None
        self._scene: object | None = None
        self._thread: threading.Thread | None = None
        self._cond = threading.Condition()
        self._slot: tuple[TickState, list[tuple[float, str]]] | None = None
        self._stop = False
        self._busy = False
        self._period_s = 1.0 / self.config.live_rate_hz
        self._next_wall = 0.0
        self._pending_events: list[tuple[float, str]] = []
        self._latest: TickState | None = None
        self._taken = self._drawn = self._replaced = 0
        self._draw_s = self._on_tick_s = 0.0
        self._sent: dict[tuple[str, str], object] = {}
        self._snapshot: object | None = None
        self.error: BaseException | None = None
        self.web_url = ""

    # -- lifetime ---------------------------------------------------------------------------

    def connect(self) -> str:
        """Start meshcat's server (a subprocess on 127.0.0.1) and the drawing thread; returns
        the page's URL. Raises ViewerUnavailable."""
        if self._vis is not None:
            return self.web_url
        try:
            import meshcat
        except ImportError as exc:
            raise ViewerUnavailable(
                f"meshcat is not installed ({exc}): pip install silsim[view]"
            ) from exc
        try:
            with contextlib.redirect_stdout(sys.stderr):  # meshcat prints its URL on stdout
                self._vis = meshcat.Visualizer(zmq_url=self._zmq_url)
        except Exception as exc:  # server start or zmq connect failed
            raise ViewerUnavailable(str(exc)) from exc
        self.web_url = str(self._vis.url())  # type: ignore[attr-defined]
        if self._faces is not None:  # the scene now, not on the loop's first tick
            self._build(check_faces(self._faces, int(np.max(self._faces)) + 1))
        self._stop = False
        self._thread = threading.Thread(target=self._worker, name="silsim-live-view", daemon=True)
        self._thread.start()
        return self.web_url

    def close(self) -> None:
        """Draw the latest state, stop the thread and the server. Idempotent."""
        if self._thread is not None:
            self._submit()
            with self._cond:
                self._stop = True
                self._cond.notify()
            self._thread.join(timeout=10.0)
            self._thread = None
        if self._vis is not None:
            proc = getattr(self._vis.window, "server_proc", None)  # type: ignore[attr-defined]
            if proc is not None:
                proc.kill()
                proc.wait(timeout=10.0)
            self._vis = None

    disconnect = close

    def flush(self, timeout_s: float = 10.0) -> bool:
        """Draw the latest state now and wait until it is drawn; False on timeout."""
        self._submit()
        end = time.perf_counter() + timeout_s
        with self._cond:
            while self._slot is not None or self._busy:
                left = end - time.perf_counter()
                if left <= 0 or self._thread is None:
                    return False
                self._cond.wait(left)
        return True

    def __enter__(self) -> LiveView:
        self.connect()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def stats(self) -> LiveStats:
        return LiveStats(self._taken, self._drawn, self._replaced, self._draw_s, self._on_tick_s)

    # -- the loop's side --------------------------------------------------------------------

    def on_tick(self, state: TickState) -> None:
        t0 = time.perf_counter()
        if state.events:
            self._pending_events.extend((state.t_s, e) for e in state.events)
        if self._vis is None:
            return
        # a copy of the latest state (the loop may reuse its arrays), drawn when due or at
        # the end (flush / close)
        self._latest = TickState(
            state.t_s,
            np.array(state.q, dtype=float),
            np.array(state.tissue_vertices_m, dtype=np.float32),
            dict(state.instruments),
            (),
        )
        if t0 >= self._next_wall:
            self._next_wall = t0 + self._period_s
            self._submit()
        self._on_tick_s += time.perf_counter() - t0

    def _submit(self) -> None:
        """Hand the latest state (and the events since the last one) to the drawing thread."""
        snap, self._latest = self._latest, None
        if snap is None:
            return
        events, self._pending_events = self._pending_events, []
        with self._cond:
            if self._slot is not None:  # not drawn yet: replaced, its events kept
                self._replaced += 1
                events = self._slot[1] + events
            self._slot = (snap._replace(events=tuple(e for _, e in events)), events)
            self._taken += 1
            self._cond.notify()

    # -- the drawing thread -----------------------------------------------------------------

    def _worker(self) -> None:
        while True:
            with self._cond:
                while self._slot is None and not self._stop:
                    self._cond.wait()
                slot, self._slot = self._slot, None
                stop = self._stop
                self._busy = slot is not None
            if slot is not None and self.error is None:
                t0 = time.perf_counter()
                try:
                    self._draw(*slot)
                    self._drawn += 1
                except Exception as exc:  # the run goes on without its viewer
                    self.error = exc
                    print(f"silsim view: the live view stopped: {exc}", file=sys.stderr)
                self._draw_s += time.perf_counter() - t0
            with self._cond:
                self._busy = False
                self._cond.notify_all()
            if stop:
                return

    def _build(self, faces: np.ndarray) -> None:
        """The scene's static part (the robot, cues, frustum, labels' places)."""
        from teleop.view.scene import RunScene

        vis = self._vis
        self._scene = scene = RunScene(faces, self.config)
        scene.draw_static(vis)
        self._tissue_material = scene.tissue_material()
        for k, path in enumerate(("label/left", "label/right", "label/events")):
            vis[path].set_transform(_label_pose(k))  # type: ignore[index]

    def _draw(self, state: TickState, events: list[tuple[float, str]]) -> None:
        import meshcat.geometry as mg

        from teleop.view.animation import PoseSnapshot
        from teleop.view.cue import CUE_RGB
        from teleop.view.scene import SIDES, TISSUE
        from teleop.view.shapes import sprite_text

        vis = self._vis
        cfg = self.config
        n = len(state.tissue_vertices_m)
        if self._scene is None:
            self._build(grid_faces(n))
        scene = self._scene
        check_faces(scene.faces, n)  # type: ignore[attr-defined]
        frame = scene.frame(state, events_since_last=bool(state.events))  # type: ignore[attr-defined]
        # every pose in one message: a two-key meshcat animation holding this state (one
        # set_transform per node would be ~50 round trips a draw); colours and visibility as
        # properties, when they change (they reach a browser that connects later, too)
        if self._snapshot is None:
            self._snapshot = PoseSnapshot(tuple(frame.poses), vis.path.lower())  # type: ignore[attr-defined]
        window = vis.window  # type: ignore[attr-defined]
        window.zmq_socket.send_multipart([b"set_animation", b"", self._snapshot.pack(frame.poses)])
        window.zmq_socket.recv()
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
                mg.TriangularMeshGeometry(v, scene.faces), self._tissue_material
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
