"""The simulation examples run headless and print what they promise."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_bench_indent_example(tmp_path: Path) -> None:
    png = tmp_path / "frame.png"
    out = subprocess.run([sys.executable, str(ROOT / "examples" / "bench_indent.py"),
                          "--depth-mm", "6", "--png", str(png)], capture_output=True, text=True,
                         timeout=120, cwd=ROOT)
    assert out.returncode == 0, out.stderr[-2000:]
    force = float(re.search(r"force=([0-9.]+) N", out.stdout).group(1))
    assert 1.0 < force < 4.0
    assert png.stat().st_size > 1000
