"""The session report: scores.png and a one-page report.html with every image inlined."""

from __future__ import annotations

import base64
import html
from typing import TYPE_CHECKING

from teleop.outputs import OutputDir
from teleop.session.scoring import SCORE_FORMULA

if TYPE_CHECKING:
    from teleop.session.session import SessionReport

__all__ = ["write_report"]


def _scores_png(od: OutputDir, report: SessionReport) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3))
    names = [s.scenario for s in report.scores]
    vals = [s.score for s in report.scores]
    ax.bar(names, vals, color=["tab:green" if v >= 70 else "tab:orange" for v in vals])
    ax.set_ylim(0, 100)
    ax.set_ylabel("score")
    ax.set_title(f"trainee {report.trainee}: session score {report.score:.1f}")
    fig.tight_layout()
    part = od.partial_path("scores.png")
    fig.savefig(part, dpi=90, format="png")
    plt.close(fig)
    od.commit(part, "scores.png")


def _img(od: OutputDir, rel: str) -> str:
    path = od.path / rel
    if not path.is_file():
        return ""
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img alt="{html.escape(rel)}" src="data:image/png;base64,{data}">'


def _fmt(v: object) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.3g}"
    if isinstance(v, dict):
        return ", ".join(f"{k} {_fmt(x)}" for k, x in v.items())
    return html.escape(str(v))


def write_report(od: OutputDir, report: SessionReport) -> None:
    """Write scores.png and report.html into the session folder."""
    _scores_png(od, report)
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>silsim session: {html.escape(report.trainee)}</title>",
        "<style>body{font-family:sans-serif;max-width:980px;margin:2em auto}"
        "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 8px;"
        "text-align:left}img{max-width:100%}h2{margin-top:1.5em}</style></head><body>",
        f"<h1>Training session: trainee <em>{html.escape(report.trainee)}</em></h1>",
        f"<p>Estimator <b>{html.escape(report.estimator)}</b>, seed {report.seed}. "
        f"Session score <b>{report.score:.1f}</b> / 100 (mean of the scenarios).</p>",
        f"<p>Score per scenario: <code>{html.escape(SCORE_FORMULA)}</code></p>",
        _img(od, "scores.png"),
    ]
    for s in report.scores:
        rows = [
            ("score", s.score),
            ("time in band, true [s]", s.time_in_band_true_s),
            ("time in band, shown [s]", s.time_in_band_shown_s),
            ("peak true force [N]", s.peak_force_true_n),
            ("overloads (true Red excursions)", s.overloads),
            ("overloads warned in time", s.overloads_warned_in_time),
            ("false warnings", s.false_warnings),
            ("collisions", s.collisions),
            ("clamps", s.clamps),
            ("RCM error max [mm]", s.rcm_error_max_m * 1e3),
            ("completion [s]", s.completion_s),
            ("late [s]", s.late_s),
        ]
        parts.append(f"<h2>{html.escape(s.scenario)}: {s.score:.1f}</h2><table>")
        parts += [f"<tr><th>{html.escape(k)}</th><td>{_fmt(v)}</td></tr>" for k, v in rows]
        parts.append("</table>")
        for png in ("forces.png", "haptic_cmd.png", "rcm.png"):
            parts.append(_img(od, f"{s.scenario}/{png}"))
        if (od.path / s.scenario / "replay.html").is_file():  # teleop.view's replay page
            link = html.escape(f"{s.scenario}/replay.html", quote=True)
            parts.append(
                f"<p><a href='{link}'>Replay of this run</a>: the robot, the tissue and the "
                "force cue in 3D, the endoscope frames and the force plot (opens offline).</p>"
            )
    parts.append("</body></html>")
    od.write_text("report.html", "\n".join(parts))
