"""The replay page: one self-contained HTML file (no server, no network) of a recorded run.

The 3D pane is meshcat's viewer playing a meshcat animation of the run (`static_html()` of a
visualizer on an `OfflineWindow`); beside it the endoscope frames and the force plot follow
the animation's clock (`teleop.view.panel`). Size: meshcat's viewer (~0.85 MB), the robot's
moving parts at `replay_rate_hz`, the tissue's shapes at `tissue_rate_hz`, the JPEG frames
at `frame_rate_hz`, the plot's series (all ticks, at most `_PLOT_POINTS` per series).
"""

from __future__ import annotations

import base64
import json
import math
import os
from pathlib import Path
from typing import NamedTuple

import numpy as np

from teleop.outputs import first_existing
from teleop.view.config import ViewConfig
from teleop.view.cue import BANDS, CUE_RGB
from teleop.view.errors import InvalidViewOption
from teleop.view.mesh import vertex_normals
from teleop.view.replay_data import SIDES, ReplayData

__all__ = ["PageInfo", "build_page", "check_html_path", "write_page"]

_PLOT_POINTS = 6000


class PageInfo(NamedTuple):
    """What a written page holds."""

    path: Path
    bytes: int
    display_samples: int
    tissue_shapes: int
    endoscope_frames: int
    duration_s: float


def _tissue_samples(t_s: np.ndarray, rate_hz: float) -> list[int]:
    """Display indices kept as tissue shapes: one per 1/rate_hz of sim time, and the last."""
    keep, next_t = [], -math.inf
    for i, t in enumerate(t_s):
        if t >= next_t - 1e-9:
            keep.append(i)
            next_t = t + 1.0 / rate_hz
    if keep[-1] != len(t_s) - 1:
        keep.append(len(t_s) - 1)
    return keep


def _clean(values: np.ndarray, digits: int = 4) -> list:
    """JSON-safe floats (NaN/inf -> null)."""
    return [round(float(v), digits) if math.isfinite(v) else None for v in values]


def _panel_data(data: ReplayData, cfg: ViewConfig, title: str) -> dict:
    from haptics.config import HapticConfig

    bands = HapticConfig()
    n = len(data.tick_t_s)
    stride = max(1, math.ceil(n / _PLOT_POINTS))
    sl = slice(0, n, stride)
    ticks: dict = {"t": _clean(data.tick_t_s[sl])}
    s = data.series
    for side in SIDES:
        ticks[side] = {
            "true": _clean(s[f"{side}_force_true_n"][sl], 3),
            "est": _clean(s[f"{side}_force_est_n"][sl], 3),
            "sigma": _clean(s[f"{side}_sigma_n"][sl], 3),
            "cmd": _clean(s[f"{side}_haptic_cmd_n"][sl], 3),
            "band": [int(b) for b in s[f"{side}_band"][sl]],
            "withheld": [bool(b) for b in s[f"{side}_withheld"][sl]],
            "warn": [bool(b) for b in s[f"{side}_warning"][sl]],
        }
    return {
        "title": title or "silsim replay",
        "duration": float(max(data.tick_t_s[-1], data.t_s[-1])),
        "t0": 0.0,
        "ticks": ticks,
        "bands": list(BANDS),
        "colours": {k: list(v) for k, v in CUE_RGB.items()},
        "green_max_n": bands.green_max_n,
        "red_min_n": bands.red_min_n,
        "full_scale_n": cfg.force_full_scale_n,
        "haptic_full_scale_n": float(
            max(
                bands.device_force_max_n,
                *(np.nanmax(np.abs(s[f"{side}_haptic_cmd_n"]), initial=0.0) for side in SIDES),
            )
        ),
        "event_show_s": cfg.event_show_s,
        "events": [
            [float(t), str(x)] for t, x in zip(data.event_t_s, data.event_text, strict=True)
        ],
        "frames": {
            "t": [float(t) for t in data.frame_t_s],
            "jpeg": [base64.b64encode(b).decode("ascii") for b in data.frames_jpeg],
        },
    }


def build_page(data: ReplayData, config: ViewConfig | None = None, title: str = "") -> str:
    """The page's HTML for a recorded run."""
    import meshcat

    from teleop.view.animation import RunAnimation
    from teleop.view.offline import OfflineWindow
    from teleop.view.panel import PANEL_CSS, PANEL_HTML, PANEL_JS
    from teleop.view.scene import RunScene
    from teleop.view.shapes import morph_mesh

    cfg = config or ViewConfig()
    scene = RunScene(data.tissue_faces, cfg)
    frames, prev_t = [], -math.inf
    for k in range(len(data.t_s)):
        state = data.display_state(k)
        frames.append(scene.frame(state, data.events_between(prev_t, state.t_s)))
        prev_t = state.t_s
    shapes = _tissue_samples(data.t_s, cfg.tissue_rate_hz)
    verts = [data.tissue_vertices_m[i] for i in shapes]
    normals = [vertex_normals(v, data.tissue_faces) for v in verts]
    morph = len(shapes) > 1
    tissue = morph_mesh(verts[0], data.tissue_faces, normals[0], verts, normals) if morph else None

    vis = meshcat.Visualizer(window=OfflineWindow())
    scene.draw(vis, data.display_state(0), tissue=tissue, morph=morph)
    first = frames[0]
    static = [
        p for p in first.poses if all(np.array_equal(f.poses[p], first.poses[p]) for f in frames)
    ]
    for path, T in first.poses.items():
        vis[path].set_transform(T)
    for path, colour in first.colours.items():
        vis[path].set_property("color", [*CUE_RGB[colour], 1.0])
    for path, shown in first.visible.items():
        vis[path].set_property("visible", bool(shown))
    if len(frames) > 1:
        root = vis.path.lower()
        anim = RunAnimation(
            frames, root, [float(data.t_s[i]) for i in shapes] if morph else (), static
        )
        vis.set_animation(anim, play=True, repetitions=1)
    html = vis.static_html()
    run = json.dumps(_panel_data(data, cfg, title), separators=(",", ":"), allow_nan=False)
    run = run.replace("</", "<\\/")  # no "</script>" inside the script
    head = f"<style>{PANEL_CSS}</style>\n</head>"
    body = f"{PANEL_HTML}\n<script>const SILSIM_RUN = {run};\n{PANEL_JS}</script>\n</body>"
    if "</head>" not in html or "</body>" not in html:
        raise InvalidViewOption("meshcat page", "no head/body", "meshcat's static_html layout")
    html = html.replace("</head>", head, 1)
    end = html.rfind("</body>")  # the last one: meshcat's script may hold the string too
    return html[:end] + body + html[end + len("</body>") :]


def check_html_path(path: Path | str) -> Path:
    """The page's path, which must end in .html (or .htm) in a folder that exists or can be
    made (checked before a run, so a run is not lost to its page); raises InvalidViewOption."""
    path = Path(path)
    if path.suffix.lower() not in (".html", ".htm"):
        raise InvalidViewOption("html path", str(path), "a file name ending in .html")
    try:
        is_folder = path.is_dir()
        folder = first_existing(path.absolute().parent)
    except OSError as exc:  # a name too long, a link loop
        raise InvalidViewOption("html path", str(path), f"a usable path ({exc.strerror})") from None
    if is_folder:
        raise InvalidViewOption("html path", str(path), "a file name ending in .html, not a folder")
    if not folder.is_dir():  # under a file or a broken link: no folder can be made
        raise InvalidViewOption("html path", str(path), f"a path whose {folder} is a folder")
    return path


def write_page(
    data: ReplayData, path: Path | str, config: ViewConfig | None = None, title: str = ""
) -> PageInfo:
    """Write the page (atomically: a temporary file renamed into place)."""
    path = check_html_path(path)
    cfg = config or ViewConfig()
    html = build_page(data, cfg, title)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(html, encoding="utf-8")
    os.replace(tmp, path)
    return PageInfo(
        path,
        path.stat().st_size,
        len(data.t_s),
        len(_tissue_samples(data.t_s, cfg.tissue_rate_hz)) if len(data.t_s) > 1 else 1,
        len(data.frames_jpeg),
        data.duration_s,
    )
