"""Sweeps: a cell's row equals running that cell alone; the merged table and summary."""

import csv
import os

import pytest

from teleop.run import run_scenario
from teleop.sweep import SWEEP_COLUMNS, SweepCell, grid, run_cell, run_sweep


def test_sweep_rows_equal_each_cell_alone(tmp_path):
    cells = grid(["indentation", "retraction"], [0], ["none"], ["oracle"], seconds=0.6)
    res = run_sweep(cells, workers=2, out=tmp_path)
    assert [r["scenario"] for r in res.rows] == ["indentation", "retraction"]
    for cell, row in zip(cells, res.rows, strict=True):
        alone = run_scenario(cell.scenario, estimator="oracle", seconds=0.6).summary
        for k in SWEEP_COLUMNS:
            if k in alone and k not in ("wall_s", "real_time_factor", "trainee"):
                assert row[k] == alone[k], k
    with (tmp_path / "sweep.csv").open() as f:
        assert len(list(csv.DictReader(f))) == 2
    assert (tmp_path / "summary.json").is_file()


@pytest.mark.slow
def test_sweep_on_a_local_ray_instance(tmp_path, monkeypatch):
    """A local Ray head (`ray start --head`), the cell sent with --ray auto."""
    import secrets
    import shutil
    import subprocess

    pytest.importorskip("ray")
    exe = shutil.which("ray")
    if exe is None:
        pytest.skip("the ray CLI is not on PATH")
    # Ray >= 2.5x requires a token: the head and this driver share one
    monkeypatch.setenv("RAY_AUTH_TOKEN", secrets.token_hex(32))
    monkeypatch.setenv("RAY_USAGE_STATS_ENABLED", "0")
    env = dict(os.environ)
    subprocess.run(
        [exe, "start", "--head", "--num-cpus", "2", "--include-dashboard", "false"],
        check=True, capture_output=True, env=env, timeout=180,
    )  # fmt: skip
    try:
        cell = SweepCell("indentation", 0, "careless", "oracle", 0.6)
        res = run_sweep([cell], ray="auto", out=tmp_path)
    finally:
        subprocess.run([exe, "stop", "--force"], capture_output=True, env=env, timeout=180)
    alone = run_cell(cell)
    for k in SWEEP_COLUMNS:
        if k not in ("wall_s", "real_time_factor"):
            assert res.rows[0][k] == alone[k], k
