"""Ctrl-C: SIGINT to a running real-time loop stops every thread within a second, and the run
ends cleanly (exit 0, its summary printed, cause 'interrupted'), even with inference stalled."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest


def _start(*extra: str) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=os.getcwd())
    proc = subprocess.Popen(
        [sys.executable, "-m", "teleop.realtime.fakes", "--seconds", "120", *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    deadline = time.monotonic() + 120.0
    for line in proc.stderr:  # the runner logs 'real-time loop started' once threads run
        if "real-time loop started" in line or time.monotonic() > deadline:
            break
    return proc


@pytest.mark.parametrize("extra", [(), ("--stall",)], ids=["running", "inference-stalled"])
def test_sigint_stops_the_threads_within_a_second(extra):
    proc = _start(*extra)
    try:
        time.sleep(1.0)  # let frames flow (and, with --stall, inference get stuck)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60.0)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "Traceback" not in err
    summary = json.loads(out)
    assert summary["cause"] == "interrupted"
    assert summary["detail"] == "SIGINT (Ctrl-C)"
    assert summary["stop_s"] < 1.0
    if extra:  # the stalled inference thread is stuck in the estimator: left, named
        assert summary["abandoned"] in ([], ["inference"])
    else:
        assert summary["abandoned"] == []
