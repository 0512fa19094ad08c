"""The rendering examples run headless and print what they promise; the deformation signal
bound (3 N: at least 2x the reference renderer's) holds."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _run(script: str, *args: str, timeout: int = 300) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": "egl"}
    return subprocess.run(
        [sys.executable, str(ROOT / "examples" / script), *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=ROOT,
        env=env,
    )


def test_deformation_signal_bound_at_3n(tmp_path: Path) -> None:
    # The bound: at 3 N the signal is at least twice the reference renderer's.
    png = tmp_path / "strip.png"
    out = _run("deformation_signal.py", "--json", "--size", "384", "--strip", str(png))
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout)
    assert res["force_n"] == pytest.approx([1.0, 2.0, 3.0, 4.0], abs=0.1)
    assert res["signal_endoscope_dn"][2] >= 2.0 * res["signal_reference_dn"][2]
    # The tissue within 10 mm of the contact: ~660 pixels at 384 px with the endoscope 10 mm
    # into the port and the tissue 125 mm below the incision; an empty or collapsed mask
    # would fall far below this.
    assert all(p > 400 for p in res["pixels"])
    assert png.stat().st_size > 20000


def test_deformation_signal_rejects_bad_levels() -> None:
    out = _run("deformation_signal.py", "--levels", "9")
    assert out.returncode == 2 and "levels" in out.stderr and "Traceback" not in out.stderr


def test_render_cost_example() -> None:
    out = _run("render_cost.py", "--json", "--sizes", "64", "--frames", "3", "--t", "0.05")
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout)
    assert set(res["ratio"]["64"]) >= {"reference", "endoscope", "endoscope+optics"}
    assert all(v > 0 for v in res["median_ms"]["64"].values())  # each configuration timed
    # what it timed is what it names: the reference look and the lens change the picture, the
    # cull of the geoms the lens cannot see does not, and no frame is blank
    diff = res["frame_diff_from_endoscope_dn"]["64"]
    assert diff["reference"] > 5.0 and diff["endoscope+optics"] > 1.0
    assert diff["endoscope_all_geoms"] == 0.0
    assert all(20.0 < m < 235.0 for m in res["frame_mean_dn"]["64"].values())


def test_endoscope_view_example_with_optics(tmp_path: Path) -> None:
    png = tmp_path / "view.png"
    out = _run(
        "endoscope_view.py", "--t", "0.05", "--size", "64", "--optics", "dataset", "--out", str(png)
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert "right tip force" in out.stdout and png.stat().st_size > 500


def test_crack_count_example() -> None:
    out = _run("crack_count.py", "--json", "--sizes", "96", "--seconds", "0.3", "--every", "0.1")
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout)
    assert res["frames"] == 3 and res["cracks"]["endoscope_96"] == 0


def test_bench_deformation_signal_example() -> None:
    out = _run("bench_deformation_signal.py", "--json", "--size", "64", "--levels", "1")
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout)
    assert res["force_n"][0] == pytest.approx(1.0, abs=0.1)
    assert set(res["endoscope"]) == {"frontal", "lateral", "oblique"}
    assert res["ratio"]["frontal"][0] >= 2.0  # head-on the dent now shows
