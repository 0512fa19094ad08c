"""What a run saves for its replay (`replay.npz` in its output folder) and how it is read.

    t_s (K,), q (K, nq), tissue_vertices_m (K, n, 3) float32: the robot and the tissue at the
        display rate (`ViewConfig.replay_rate_hz`) of simulated time;
    tissue_faces (m, 3) int32;
    tick_t_s (N,) and, per side in {left, right}, <side>_<field> (N,) for every control tick:
        force_true_n, force_est_n, sigma_n, band (index into cue.BANDS), withheld,
        haptic_cmd_n, warning, and <side>_tip_pos_m (N, 3);
    display_tick (K,): the tick each display sample is;
    event_t_s (E,), event_text (E,): the loop's clamp / collision events;
    frame_t_s (F,), frame_bytes, frame_offsets (F + 1,): endoscope frames as JPEG.

A plain npz of numeric and unicode arrays (no pickles), written atomically.
"""

from __future__ import annotations

import os
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from teleop.tick import InstrumentTick, TickState
from teleop.view.cue import BANDS
from teleop.view.errors import ReplayFormatError, ReplayNotFound

__all__ = ["FORMAT_VERSION", "REPLAY_NAME", "SERIES_FIELDS", "ReplayData", "load_replay"]

FORMAT_VERSION = 1
REPLAY_NAME = "replay.npz"
SIDES = ("left", "right")
SERIES_FIELDS: tuple[str, ...] = (
    "force_true_n",
    "force_est_n",
    "sigma_n",
    "band",
    "withheld",
    "haptic_cmd_n",
    "warning",
    "tip_pos_m",
)
_ARRAYS = (
    "format_version",
    "t_s",
    "q",
    "tissue_vertices_m",
    "tissue_faces",
    "tick_t_s",
    "display_tick",
    "event_t_s",
    "event_text",
    "frame_t_s",
    "frame_bytes",
    "frame_offsets",
    *(f"{s}_{f}" for s in SIDES for f in SERIES_FIELDS),
)


@dataclass(frozen=True, eq=False)
class ReplayData:
    """A recorded run (see the module docstring for the arrays and their units)."""

    t_s: np.ndarray
    q: np.ndarray
    tissue_vertices_m: np.ndarray
    tissue_faces: np.ndarray
    tick_t_s: np.ndarray
    series: dict[str, np.ndarray]
    display_tick: np.ndarray
    event_t_s: np.ndarray
    event_text: np.ndarray
    frame_t_s: np.ndarray
    frames_jpeg: tuple[bytes, ...]

    @property
    def duration_s(self) -> float:
        return float(self.tick_t_s[-1] - self.tick_t_s[0]) if len(self.tick_t_s) else 0.0

    def instrument(self, side: str, tick: int) -> InstrumentTick:
        s = self.series
        return InstrumentTick(
            float(s[f"{side}_force_true_n"][tick]),
            float(s[f"{side}_force_est_n"][tick]),
            float(s[f"{side}_sigma_n"][tick]),
            BANDS[int(s[f"{side}_band"][tick])],
            bool(s[f"{side}_withheld"][tick]),
            float(s[f"{side}_haptic_cmd_n"][tick]),
            bool(s[f"{side}_warning"][tick]),
            tuple(float(x) for x in s[f"{side}_tip_pos_m"][tick]),  # type: ignore[arg-type]
        )

    def display_state(self, k: int) -> TickState:
        """The k-th display sample as a TickState (no events: see `events_between`)."""
        tick = int(self.display_tick[k])
        return TickState(
            float(self.t_s[k]),
            self.q[k],
            self.tissue_vertices_m[k],
            {side: self.instrument(side, tick) for side in SIDES},
            (),
        )

    def events_between(self, t0_s: float, t1_s: float) -> bool:
        """Any event in (t0, t1]."""
        e = self.event_t_s
        return bool(np.any((e > t0_s) & (e <= t1_s)))

    def save(self, path: Path | str) -> Path:
        """Write the npz atomically (a temporary file renamed into place)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        offsets = np.cumsum([0, *(len(b) for b in self.frames_jpeg)]).astype(np.int64)
        blob = np.frombuffer(b"".join(self.frames_jpeg), dtype=np.uint8)
        arrays = {
            "format_version": np.array(FORMAT_VERSION),
            "t_s": self.t_s,
            "q": self.q,
            "tissue_vertices_m": self.tissue_vertices_m.astype(np.float32),
            "tissue_faces": self.tissue_faces.astype(np.int32),
            "tick_t_s": self.tick_t_s,
            "display_tick": self.display_tick.astype(np.int64),
            "event_t_s": self.event_t_s,
            "event_text": self.event_text.astype(str),
            "frame_t_s": self.frame_t_s,
            "frame_bytes": blob,
            "frame_offsets": offsets,
            **self.series,
        }
        tmp = path.with_name(path.name + ".part")
        with open(tmp, "wb") as f:
            np.savez_compressed(f, **arrays)
        os.replace(tmp, path)
        return path


def load_replay(path: Path | str) -> ReplayData:
    """Read a replay: `path` is the npz or a run's output folder holding `replay.npz`.

    Raises ReplayNotFound (no such file) or ReplayFormatError (not a replay of this format).
    """
    path = Path(path)
    if path.is_dir():
        path = path / REPLAY_NAME
    if not path.is_file():
        raise ReplayNotFound(
            str(path),
            "record one with `silsim run --out DIR --html FILE` (it writes DIR/replay.npz)",
        )
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:  # truncated: BadZipFile
        raise ReplayFormatError(str(path), f"not a readable npz ({exc})") from exc
    missing = [k for k in _ARRAYS if k not in arrays]
    if missing:
        raise ReplayFormatError(str(path), f"missing {', '.join(missing)}", _ARRAYS)
    if int(arrays["format_version"]) != FORMAT_VERSION:
        raise ReplayFormatError(
            str(path),
            f"format {int(arrays['format_version'])}, this version reads {FORMAT_VERSION}",
        )
    k, n = len(arrays["t_s"]), len(arrays["tick_t_s"])
    v = arrays["tissue_vertices_m"]
    if k == 0 or n == 0 or arrays["q"].shape[0] != k or v.ndim != 3 or v.shape[0] != k:
        raise ReplayFormatError(
            str(path), "empty, or t_s / q / tissue_vertices_m disagree in length"
        )
    if np.any(arrays["display_tick"] >= n) or np.any(arrays["display_tick"] < 0):
        raise ReplayFormatError(str(path), "display_tick points outside the ticks")
    offsets = arrays["frame_offsets"]
    blob = arrays["frame_bytes"].tobytes()
    frames = tuple(blob[offsets[i] : offsets[i + 1]] for i in range(len(offsets) - 1))
    series = {f"{s}_{f}": arrays[f"{s}_{f}"] for s in SIDES for f in SERIES_FIELDS}
    return ReplayData(
        t_s=arrays["t_s"],
        q=arrays["q"],
        tissue_vertices_m=v,
        tissue_faces=arrays["tissue_faces"],
        tick_t_s=arrays["tick_t_s"],
        series=series,
        display_tick=arrays["display_tick"],
        event_t_s=arrays["event_t_s"],
        event_text=arrays["event_text"],
        frame_t_s=arrays["frame_t_s"],
        frames_jpeg=frames,
    )
