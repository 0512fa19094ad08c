"""The simulation examples run headless and print what they promise."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
"""This checkout's packages first (an installed copy elsewhere must not stand in for them)."""


def test_bench_indent_example(tmp_path: Path) -> None:
    png = tmp_path / "frame.png"
    out = subprocess.run(
        [
            sys.executable,
            str(ROOT / "examples" / "bench_indent.py"),
            "--depth-mm",
            "6",
            "--png",
            str(png),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
        env=ENV,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    force = float(re.search(r"force=([0-9.]+) N", out.stdout).group(1))
    assert 1.0 < force < 4.0
    assert png.stat().st_size > 1000


def test_endoscope_view_example(tmp_path: Path) -> None:
    png = tmp_path / "view.png"
    out = subprocess.run(
        [
            sys.executable,
            str(ROOT / "examples" / "endoscope_view.py"),
            "--t",
            "0.1",
            "--size",
            "64",
            "--out",
            str(png),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
        env=ENV,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert "right tip force" in out.stdout and png.stat().st_size > 500


def test_bench_sim_cli_json() -> None:
    import json

    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "teleop.cli",
            "bench",
            "sim",
            "--seconds",
            "0.5",
            "--size",
            "64",
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=180,
        cwd=ROOT,
        env=ENV,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout)
    for key in ("physics_steps_per_s", "real_time_factor", "render_ms", "model_compile_s"):
        assert key in res
    assert set(res["render_ms"]) == {"384", "224", "128"}
    assert res["physics_steps_per_s"] > 0 and res["real_time_factor"] > 0
    for size in ("384", "224"):  # the figures: median and p95 at both sizes
        cost = res["render_ms"][size]
        assert 0 < cost["median"] <= cost["p95"], size
    assert res["model_compile_s"] > 0 and res["frames"] == 30
    # the robot it timed moved as the mechanism allows: the instrument through its remote
    # centre and the platform's loops closed (deterministic figures of the same run)
    assert res["seconds_simulated"] == 0.5 and res["nv"] > 0
    assert 0 <= res["rcm_error_p99_m"] < 5e-4 and 0 <= res["closure_residual_max_m"] < 1e-4


def test_bench_sim_bad_input() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "teleop.cli", "bench", "sim", "--seconds", "0"],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
        env=ENV,
    )
    assert out.returncode == 2 and "seconds" in out.stderr and "Traceback" not in out.stderr


def test_bench_indent_sweep_example() -> None:
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "bench_indent.py"), "--sweep", "--depth-mm", "4"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
        env=ENV,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert "load_n  unload_n" in out.stdout and "MuJoCo warnings none" in out.stdout
