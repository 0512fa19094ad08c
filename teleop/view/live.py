"""The live view: a TickObserver that shows the run in meshcat while it runs, served on
loopback only (meshcat's zmq and web servers bound to 127.0.0.1).

    with LiveView(faces=flex_faces(sim.model)) as view:   # connect(): starts the viewer
        print(view.web_url)                              # http://127.0.0.1:7000/static/
        loop.run(observers=[view])

The drawing runs in its own process (`teleop.view.live_draw`, which starts meshcat's server,
teleop.view.meshcat_server, both niced), so the loop's process keeps its GIL and its CPU:
in the loop's thread `on_tick` only copies the state and, at most `live_rate_hz` times per
wall-clock second, puts it in an outbox; a sender thread pickles it down a pipe and waits
for the drawing to finish (a newer state replaces one still in the outbox, its events kept:
the loop never waits for the viewer). `flush` / `close` hand over the last one.
"""

from __future__ import annotations

import sys
import threading
import time
from typing import NamedTuple

import numpy as np

from teleop.tick import TickState
from teleop.view.config import ViewConfig
from teleop.view.errors import ViewerUnavailable

__all__ = ["LiveStats", "LiveView"]


class LiveStats(NamedTuple):
    """What the live view did: states sent to the drawing process (`taken`), drawn, replaced
    in the outbox by a newer one before they were sent; the drawing time and the time spent
    in on_tick (the loop's thread) [s]."""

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
        self._cond = threading.Condition()
        self._outbox: tuple[TickState, list[tuple[float, str]]] | None = None
        self._in_flight = False
        self._stop = False
        self._sender: threading.Thread | None = None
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
        self.web_url = text
        self._stop = False
        self._sender = threading.Thread(
            target=self._send_loop, name="silsim-live-send", daemon=True
        )
        self._sender.start()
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
        with self._cond:
            self._stop = True
            self._cond.notify_all()
        if self._sender is not None:
            self._sender.join(30.0)
            self._sender = None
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
        # a copy of the latest state (the loop may reuse its arrays): handed over when due,
        # or at the end (flush / close)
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
        """Put the latest state (and the events since the last) in the sender's outbox; one
        still waiting there is replaced (its events kept)."""
        snap, self._latest = self._latest, None
        if snap is None:
            return
        events, self._pending_events = self._pending_events, []
        with self._cond:
            if self._outbox is not None:
                self._replaced += 1
                events = self._outbox[1] + events
            self._outbox = (snap._replace(events=tuple(e for _, e in events)), events)
            self._cond.notify_all()

    # -- the sender thread: the only user of the pipe while the view runs ------------------

    def _send_loop(self) -> None:
        conn = self._conn
        while True:
            with self._cond:
                while self._outbox is None and not self._stop:
                    self._cond.wait()
                if self._outbox is None:
                    return
                item, self._outbox = self._outbox, None
                self._in_flight = True
            answer: tuple[str, object]
            try:
                conn.send(("draw", *item))  # type: ignore[attr-defined]
                answer = conn.recv()  # type: ignore[attr-defined]
            except (EOFError, OSError):
                answer = ("error", "the drawing process exited")
            with self._cond:
                self._taken += 1
                kind, value = answer
                if kind == "done":
                    self._drawn += 1
                    self._draw_s += value  # type: ignore[operator]
                elif self.error is None:
                    self.error = str(value)
                    print(f"silsim view: the live view stopped: {value}", file=sys.stderr)
                self._in_flight = False
                self._cond.notify_all()
                if self.error is not None:
                    self._outbox = None
                    return

    def flush(self, timeout_s: float = 10.0) -> bool:
        """Hand over the latest state now and wait until it is drawn; False on timeout or
        error."""
        if self._proc is None:
            return False
        self._submit()
        end = time.perf_counter() + timeout_s
        with self._cond:
            while (self._outbox is not None or self._in_flight) and self.error is None:
                left = end - time.perf_counter()
                if left <= 0 or self._sender is None or not self._sender.is_alive():
                    return False
                self._cond.wait(left)
        return self.error is None
