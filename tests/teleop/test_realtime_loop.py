"""The real-time mode on the real loop: `silsim run --realtime` end to end (oracle, short),
and the CNN stage's split equals the loop's CNN estimator."""

import csv
import json
import math

import numpy as np
import pytest

from teleop import cli


def test_run_realtime_writes_the_lockstep_outputs_and_the_live_figures(tmp_path, capsys):
    out = tmp_path / "run"
    code = cli.main(
        ["run", "press_cycle", "--realtime", "--estimator", "oracle", "--seconds", "1.0",
         "--out", str(out), "--json"]
    )  # fmt: skip
    captured = capsys.readouterr()
    assert code == 0, captured.err
    s = json.loads(captured.out)
    assert s == json.loads((out / "summary.json").read_text())
    assert s["mode"] == "realtime" and s["sim_s"] == pytest.approx(1.0)
    rt = s["realtime"]
    assert rt["cause"] == "completed"
    assert rt["frames"]["due"] == 60
    assert rt["frames"]["inferred"] >= 1 and rt["latency"]["n"] == rt["frames"]["inferred"]
    assert set(rt["stages"]) == {"render", "queueing", "preprocess", "network", "mapping"}
    assert rt["abandoned"] == [] and rt["stop_s"] < 1.0
    assert isinstance(rt["held_real_time"], bool)
    if not rt["held_real_time"]:  # a slow or busy machine: it said so on stderr
        assert "cannot hold real time" in captured.err
    with open(out / "trace.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 100  # one per 10 ms control tick
    assert {r["haptic_mode_right"] for r in rows} <= {"none", "idle", "numeric", "warning"}
    with open(out / "estimates.csv") as f:
        est = list(csv.DictReader(f))
    assert len(est) == 2 * rt["frames"]["inferred"]  # one per side and inferred frame
    for e in est:  # the oracle's estimate is the true force at the frame's state
        assert float(e["force_est_n"]) == pytest.approx(float(e["force_true_n"]))
        assert float(e["t_effect_s"]) >= float(e["t_exposure_s"]) - 1e-9
    assert len(s["plots"]) == 3
    for png in s["plots"]:
        assert (out / png).stat().st_size > 0


def test_run_help_offers_realtime(capsys):
    with pytest.raises(SystemExit):
        cli.main(["run", "--help"])
    assert "--realtime" in capsys.readouterr().out


def test_cnn_stage_split_equals_the_loops_cnn_estimator():
    """preprocess + infer of CnnStage give the CnnEstimator's estimates for the same frame."""
    pytest.importorskip("torch")
    from robot.geometry import SIDES
    from teleop.estimators.cnn import CnnEstimator
    from teleop.loop import LockstepLoop
    from teleop.realtime.estimator_stage import CnnStage
    from teleop.realtime.frame import CapturedFrame
    from teleop.realtime.session import _resolve

    sc = _resolve("press_cycle")
    est = CnnEstimator(seed=3)
    loop = LockstepLoop(sc, est, seconds=1.0)
    try:
        loop.sim.step(200)
        image = loop.sim.render().image
        ctx = loop.frame_context(loop.sim.reading())
        frame = CapturedFrame(image, 60, ctx.t_exposure_s, 12.5, 12.6, {"context": ctx})
        expected = CnnEstimator(seed=3).estimate(image, ctx._replace(t_exposure_s=12.5))
        stage = CnnStage(est)
        got = stage.infer(stage.preprocess(frame), frame)
    finally:
        loop.sim.close()
    assert set(got) == set(SIDES)
    for side in SIDES:
        a, b = got[side], expected[side]
        assert a.t_exposure_s == b.t_exposure_s == 12.5
        assert a.withheld == b.withheld and a.in_view == b.in_view
        for x, y in ((a.force_n, b.force_n), (a.sigma_n, b.sigma_n)):
            assert (math.isnan(x) and math.isnan(y)) or x == pytest.approx(y, abs=1e-6)
    assert np.isfinite(got["right"].force_n)  # the pressing tip is in view


def test_the_live_loop_reads_without_the_test_time_mirror(monkeypatch):
    """The mirror's second crop per tip took the latency past its target: the real-time
    session asks the estimator for the checkpoint's reading without it."""
    from teleop.realtime import session as rt_session

    asked = {}
    real = rt_session.make_estimator

    def spy(name, **kwargs):
        asked.update(kwargs)
        return real(name, **kwargs)

    monkeypatch.setattr(rt_session, "make_estimator", spy)
    rt_session.RealtimeSession("press_cycle", estimator="oracle", sim_s=0.5)
    assert asked["test_time_mirror"] is False
