"""The live view: a TickObserver that shows the run in meshcat while it runs, served on
loopback only (meshcat's zmq and web servers bound to 127.0.0.1).

    with LiveView(faces=flex_faces(sim.model)) as view:   # connect(): starts the viewer
        print(view.web_url)                              # http://127.0.0.1:7000/static/
        loop.run(observers=[view])

The drawing runs in its own process (`teleop.view.live_draw`, which starts meshcat's server,
teleop.view.meshcat_server),
so the loop's process keeps its GIL: in the loop's thread `on_tick` only copies the state
and, at most `live_rate_hz` times per wall-clock second, sends it down a pipe when the
drawing process is free (else the next due state goes when it is: the loop never waits for
the viewer; events of the ticks in between are kept). `flush` / `close` send the last one.
"""

from __future__ import annotations

import sys
import time
from typing import NamedTuple

import numpy as np

from teleop.tick import TickState
from teleop.view.config import ViewConfig
from teleop.view.errors import ViewerUnavailable

__all__ = ["LiveStats", "LiveView"]


class LiveStats(NamedTuple):
    """What the live view did: states taken from the loop, drawn, replaced before drawing."""

    taken: int
    drawn: int
    replaced: int
    draw_s_total: float
    on_tick_s_total: float


class LiveView:
    """Serves the run's scene on 127.0.0.1 and redraws it as the loop goes."""

    def __init__(
        self,
        faces: np.ndarray | None = None,
        config: ViewConfig | None = None,
        zmq_url: str | None = None,
        start_timeout_s: float = 120.0,
    ) -> None:
        self.config = config or ViewConfig()
        self._faces = None if faces is None else np.asarray(faces, dtype=np.int32)
        self._zmq_url = zmq_url
        self._start_timeout_s = start_timeout_s
        self._proc: object | None = None
        self._conn: object | None = None
        self._ready = False
        self._period_s = 1.0 / self.config.live_rate_hz
        self._next_wall = 0.0
        self._pending_events: list[tuple[float, str]] = []
        self._latest: TickState | None = None
        self._taken = self._drawn = self._replaced = 0
        self._draw_s = self._on_tick_s = 0.0
        self.error: str | None = None
        self.web_url = ""

    # -- lifetime ---------------------------------------------------------------------------

    def connect(self) -> str:
        """Start the drawing process (it starts meshcat's server on 127.0.0.1 and draws the
        scene's static part); returns the page's URL. Raises ViewerUnavailable."""
        if self._proc is not None:
            return self.web_url
        try:
            import meshcat  # noqa: F401  (fail here, with a clear message, not in the child)
        except ImportError as exc:
            raise ViewerUnavailable(
                f"meshcat is not installed ({exc}): pip install silsim[view]"
            ) from exc
        import os
        import socket
        import subprocess
        from multiprocessing.connection import Connection

        ours, theirs = socket.socketpair()
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "teleop.view.live_draw", str(theirs.fileno())],
            pass_fds=(theirs.fileno(),),
            env=env,
        )
        theirs.close()
        self._conn = Connection(ours.detach())
        self._conn.send(("config", self.config, self._faces, self._zmq_url))
        if not self._conn.poll(self._start_timeout_s):  # type: ignore[attr-defined]
            self._kill()
            raise ViewerUnavailable(f"the viewer did not start in {self._start_timeout_s:g} s")
        try:
            kind, text = self._conn.recv()  # type: ignore[attr-defined]
        except EOFError:
            kind, text = "error", "the drawing process exited"
        if kind != "ready":
            self._kill()
            raise ViewerUnavailable(text)
        self.web_url, self._ready = text, True
        print(f"silsim: live view at {self.web_url}", file=sys.stderr)
        return self.web_url

    def _kill(self) -> None:
        proc = self._proc
        if proc is not None:
            proc.terminate()  # type: ignore[attr-defined]  (its SIGTERM stops the server too)
            proc.wait(10.0)  # type: ignore[attr-defined]
        self._proc = None

    def close(self) -> None:
        """Draw the latest state, stop the drawing process and the server. Idempotent."""
        if self._proc is None:
            return
        self.flush(30.0)
        try:
            self._conn.send(("stop",))  # type: ignore[attr-defined]
        except (BrokenPipeError, OSError):
            pass
        try:
            self._proc.wait(30.0)  # type: ignore[attr-defined]
        except Exception:  # subprocess.TimeoutExpired
            self._kill()
        self._proc = None
        self._conn.close()  # type: ignore[attr-defined]

    disconnect = close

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
        if self._proc is None or self.error is not None:
            return
        # a copy of the latest state (the loop may reuse its arrays): sent when due and the
        # drawing process is free, or at the end (flush / close)
        self._latest = TickState(
            state.t_s,
            np.array(state.q, dtype=float),
            np.array(state.tissue_vertices_m, dtype=np.float32),
            dict(state.instruments),
            (),
        )
        if t0 >= self._next_wall:
            self._next_wall = t0 + self._period_s
            self._poll()
            if self._ready:
                self._send()
            else:
                self._replaced += 1
        self._on_tick_s += time.perf_counter() - t0

    def _poll(self, timeout_s: float = 0.0) -> None:
        """Read the drawing process's answers (waiting up to timeout_s for the first)."""
        conn = self._conn
        try:
            while conn.poll(timeout_s):  # type: ignore[attr-defined]
                kind, value = conn.recv()  # type: ignore[attr-defined]
                timeout_s = 0.0
                if kind == "done":
                    self._ready = True
                    self._drawn += 1
                    self._draw_s += value
                elif kind == "error" and self.error is None:
                    self.error = value
                    print(f"silsim view: the live view stopped: {value}", file=sys.stderr)
        except (EOFError, OSError):
            if self.error is None:
                self.error = "the drawing process exited"

    def _send(self) -> None:
        snap, self._latest = self._latest, None
        if snap is None:
            return
        events, self._pending_events = self._pending_events, []
        snap = snap._replace(events=tuple(e for _, e in events))
        try:
            self._conn.send(("draw", snap, events))  # type: ignore[attr-defined]
        except (BrokenPipeError, OSError):
            self.error = self.error or "the drawing process exited"
            return
        self._ready = False
        self._taken += 1

    def flush(self, timeout_s: float = 10.0) -> bool:
        """Send the latest state now and wait until it is drawn; False on timeout or error."""
        if self._proc is None:
            return False
        end = time.perf_counter() + timeout_s
        for _ in range(2):  # wait for the state in flight, send the latest, wait for it
            while not self._ready and self.error is None:
                left = end - time.perf_counter()
                if left <= 0:
                    return False
                self._poll(left)
            if self.error is not None:
                return False
            if self._latest is None:
                return True
            self._send()
        return self.error is None and self._ready
