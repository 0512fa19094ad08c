"""The replay recorder: a TickObserver that keeps what a replay needs and, when the run ends,
writes `replay.npz` into the run's output folder (and the replay page, if asked).

    rec = ReplayRecorder(out_dir, faces=flex_faces(sim.model), html_path=out_dir / "replay.html")
    loop.run(observers=[rec, ...])      # the loop calls rec.on_tick(state) every control tick
    # and rec.on_frame(frame) for each endoscope frame it renders; rec.close() writes the files

Per tick it copies a few numbers; the robot configuration and the tissue vertices are kept at
`ViewConfig.replay_rate_hz` of simulated time, frames at `frame_rate_hz` (JPEG, scaled to at
most `frame_max_px`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from teleop.tick import TickState
from teleop.view.config import ViewConfig
from teleop.view.cue import BANDS
from teleop.view.errors import InvalidViewOption
from teleop.view.mesh import check_faces, default_faces
from teleop.view.replay_data import REPLAY_NAME, SERIES_FIELDS, SIDES, ReplayData

__all__ = ["ReplayRecorder", "encode_jpeg"]


def encode_jpeg(image: np.ndarray, max_px: int, quality: int) -> bytes:
    """RGB uint8 (H, W, 3) -> JPEG bytes, scaled down to at most max_px a side."""
    import cv2

    img = np.asarray(image)
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise InvalidViewOption("frame image", (img.shape, str(img.dtype)), "(H, W, 3) uint8 RGB")
    h, w = img.shape[:2]
    s = max_px / max(h, w)
    if s < 1:
        img = cv2.resize(img, (max(1, round(w * s)), max(1, round(h * s))), cv2.INTER_AREA)
    ok, buf = cv2.imencode(".jpg", img[:, :, ::-1], [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise InvalidViewOption("frame image", img.shape, "an image OpenCV can encode")
    return buf.tobytes()


class ReplayRecorder:
    """Records a run for its replay; `close` writes `out_dir/replay.npz` (and `html_path`)."""

    def __init__(
        self,
        out_dir: Path | str,
        faces: np.ndarray | None = None,
        config: ViewConfig | None = None,
        html_path: Path | str | None = None,
        title: str = "",
        write_on_close: bool = True,
    ) -> None:
        """`faces`: the tissue's triangles (None: `mesh.default_faces`; settable until close);
        `write_on_close` False: close only ends the recording and `write()` writes (so a run
        that fails after its loop leaves no replay looking complete)."""
        self.out_dir = Path(out_dir)
        self.config = config or ViewConfig()
        self.html_path = Path(html_path) if html_path is not None else None
        self.title = title
        self.faces = faces
        self.write_on_close = write_on_close
        import cv2  # noqa: F401  (the frames' JPEG encoder: imported now, not on the first frame)

        self._period_s = 1.0 / self.config.replay_rate_hz
        self._frame_period_s = 1.0 / self.config.frame_rate_hz
        self._next_s = -math.inf
        self._next_frame_s = -math.inf
        self._tick_t: list[float] = []
        self._series: dict[str, list] = {f"{s}_{f}": [] for s in SIDES for f in SERIES_FIELDS}
        self._t: list[float] = []
        self._q: list[np.ndarray] = []
        self._verts: list[np.ndarray] = []
        self._display_tick: list[int] = []
        self._last: tuple[float, np.ndarray, np.ndarray] | None = None
        self._events: list[tuple[float, str]] = []
        self._frames: list[tuple[float, bytes]] = []
        self._closed = False
        self.data: ReplayData | None = None
        """The recording, once closed."""
        self.page_bytes: int | None = None

    @property
    def replay_path(self) -> Path:
        return self.out_dir / REPLAY_NAME

    def on_tick(self, state: TickState) -> None:
        t = float(state.t_s)
        self._tick_t.append(t)
        s = self._series
        for side in SIDES:
            inst = state.instruments[side]
            s[f"{side}_force_true_n"].append(inst.force_true_n)
            s[f"{side}_force_est_n"].append(inst.force_est_n)
            s[f"{side}_sigma_n"].append(inst.sigma_n)
            if inst.band not in BANDS:
                raise InvalidViewOption(f"{side} band", inst.band, f"one of {list(BANDS)}")
            s[f"{side}_band"].append(BANDS.index(inst.band))
            s[f"{side}_withheld"].append(inst.withheld)
            s[f"{side}_haptic_cmd_n"].append(inst.haptic_cmd_n)
            s[f"{side}_warning"].append(inst.warning)
            s[f"{side}_tip_pos_m"].append(inst.tip_pos_m)
        for e in state.events:
            self._events.append((t, str(e)))
        if t >= self._next_s - 1e-9:
            self._keep(t, state.q, state.tissue_vertices_m)
            self._next_s += self._period_s
            if self._next_s <= t:
                self._next_s = t + self._period_s
            self._last = None
        else:
            self._last = (t, np.array(state.q, dtype=float), state.tissue_vertices_m)

    def _keep(self, t: float, q: np.ndarray, verts: np.ndarray) -> None:
        self._t.append(t)
        self._q.append(np.array(q, dtype=float))
        self._verts.append(np.array(verts, dtype=np.float32))
        self._display_tick.append(len(self._tick_t) - 1)

    def on_frame(self, frame: object) -> None:
        """An endoscope frame (robot.sim.render.Frame: `image` RGB uint8, `t_exposure_s`
        [s]), as the loop hands each one it renders; kept at most at frame_rate_hz."""
        image, t_s = frame.image, float(frame.t_exposure_s)  # type: ignore[attr-defined]
        if t_s < self._next_frame_s - 1e-9:
            return
        cfg = self.config
        self._frames.append(
            (float(t_s), encode_jpeg(image, cfg.frame_max_px, cfg.frame_jpeg_quality))
        )
        self._next_frame_s += self._frame_period_s
        if self._next_frame_s <= t_s:
            self._next_frame_s = t_s + self._frame_period_s

    def recording(self) -> ReplayData:
        """What was recorded so far (needs at least one tick)."""
        if not self._tick_t:
            raise InvalidViewOption("ticks recorded", 0, ">= 1 (the run produced no tick)")
        t, q, verts, ticks = list(self._t), list(self._q), list(self._verts), self._display_tick
        ticks = list(ticks)
        if self._last is not None:  # the run's last state, between two display samples
            lt, lq, lv = self._last
            t.append(lt)
            q.append(lq)
            verts.append(np.array(lv, dtype=np.float32))
            ticks.append(len(self._tick_t) - 1)
        v = np.stack(verts)
        faces = self.faces if self.faces is not None else default_faces(v.shape[1])
        faces = check_faces(faces, v.shape[1])
        series = {}
        for key, values in self._series.items():
            dtype = (
                np.int8
                if key.endswith("_band")
                else bool
                if key.endswith(("_withheld", "_warning"))
                else float
            )
            series[key] = np.array(values, dtype=dtype)
        return ReplayData(
            t_s=np.array(t),
            q=np.stack(q),
            tissue_vertices_m=v,
            tissue_faces=faces,
            tick_t_s=np.array(self._tick_t),
            series=series,
            display_tick=np.array(ticks, dtype=np.int64),
            event_t_s=np.array([e[0] for e in self._events], dtype=float),
            event_text=np.array([e[1] for e in self._events], dtype=str),
            frame_t_s=np.array([f[0] for f in self._frames], dtype=float),
            frames_jpeg=tuple(f[1] for f in self._frames),
        )

    def close(self) -> None:
        """End the recording; writes replay.npz (and the page) unless write_on_close is
        False. A run without ticks writes nothing. Idempotent."""
        if self._closed:
            return
        self._closed = True
        if self.write_on_close:
            self.write()

    def write(self) -> Path | None:
        """Write out_dir/replay.npz and, if html_path was given, the page; returns the npz's
        path (None when no tick was recorded)."""
        if not self._tick_t:
            return None
        self.data = self.recording()
        path = self.data.save(self.replay_path)
        if self.html_path is not None:
            from teleop.view.page import write_page

            self.page_bytes = write_page(self.data, self.html_path, self.config, self.title).bytes
        return path
