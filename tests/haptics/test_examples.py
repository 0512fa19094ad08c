"""The haptics example runs headless, quickly, and shows the warning behaviour."""

import subprocess
import sys
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "haptic_warning_demo.py"


def test_haptic_warning_demo_runs():
    run = subprocess.run(
        [sys.executable, str(EXAMPLE), "--quiet"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert run.returncode == 0, run.stderr
    summary = run.stdout.strip().splitlines()[-1]
    assert summary.startswith("48 estimates")
    n_warn = int(summary.split(",")[1].split()[0])
    assert 3 <= n_warn < 48  # the NaN frame, the uncertain frame and the Red stretch


def test_haptic_warning_demo_in_process(capsys):
    import runpy

    module = runpy.run_path(str(EXAMPLE))
    assert module["main"](["--preset", "default"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert any("High/Unknown" in line for line in lines)
    assert any("numeric" in line for line in lines)
