"""The teleop examples run for a few steps."""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).parents[2]


def test_teleop_run_example(tmp_path):
    res = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "teleop_run.py"), "--seconds", "0.3"],
        capture_output=True, text=True, timeout=300, cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    assert "overload (oracle, seed 0)" in res.stdout
