"""The perception examples run headless and print what they promise."""

import json
import os
import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).parents[2] / "examples"


def test_stiffness_floor_example_reports_a_positive_floor():
    res = subprocess.run(
        [sys.executable, str(EXAMPLES / "stiffness_floor.py"), "--draws", "2", "--json"],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(EXAMPLES.parent)},  # this checkout's packages
    )
    assert res.returncode == 0, res.stderr
    floor = json.loads(res.stdout)
    assert floor["draws"] == 2 and len(floor["force_at_6mm_n"]) == 2
    # Two different stiffness draws give two different forces at the same depth, so a
    # depth-only oracle errs: the floor is strictly positive and below the force range.
    assert floor["force_at_6mm_n"][0] != floor["force_at_6mm_n"][1]
    assert 0.0 < floor["depth_oracle_mae_n"] < 2.5
