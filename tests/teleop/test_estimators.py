"""Estimators: the oracle's noise/bias/delay, and the CNN per tip on the loop's tip views
(both tips in one batch; a tip out of view is Unknown, never a number)."""

import math

import numpy as np
import pytest

from teleop.errors import CheckpointNotFound, ConfigError, UnknownChoice
from teleop.estimators import FrameContext, OracleConfig, OracleEstimator, make_estimator


def _ctx(tips=None, forces=None, t=0.5):
    tips = tips or {"left": np.array([-0.014, 0.004, -0.085]), "right": np.array([0.008, 0, -0.1])}
    T = np.eye(4)
    T[2, 3] = -0.02
    return FrameContext(t, tips, T, 70.0, forces or {"left": 0.0, "right": 2.0})


def test_oracle_is_the_truth_without_noise_and_seeded_with_it():
    e = OracleEstimator()
    out = e.estimate(None, _ctx())
    assert out["right"].force_n == 2.0 and out["right"].t_exposure_s == 0.5
    assert not out["right"].withheld and e.needs_frame is False
    noisy = [OracleEstimator(OracleConfig(noise_std_n=0.2, bias_n=0.5), seed=3) for _ in "ab"]
    a, b = (n.estimate(None, _ctx())["right"].force_n for n in noisy)
    assert a == b and a != 2.5
    assert OracleEstimator(OracleConfig(delay_s=0.1)).delay_s == 0.1
    assert e.estimate(None, _ctx(forces={"left": 0.0, "right": 4.6}))["right"].withheld
    with pytest.raises(ConfigError, match=r"oracle\.noise_std_n"):
        OracleConfig(noise_std_n=-0.1)


def test_factory_errors(tmp_path):
    with pytest.raises(UnknownChoice, match="cnn, oracle"):
        make_estimator("magic")
    with pytest.raises(CheckpointNotFound, match=r"missing\.pt"):
        make_estimator("cnn", checkpoint=tmp_path / "missing.pt")


def test_cnn_estimates_each_tip_and_unknown_out_of_view_or_hidden():
    from perception.data.projection import TipProjector
    from perception.runtime.roi import TipView
    from robot.sim.scene import SceneConfig
    from robot.sim.simulation import SimConfig, Simulation

    est = make_estimator("cnn")
    sim = Simulation(SimConfig(scene=SceneConfig(), render_size_px=256))
    try:
        sim.step(1)
        frame = sim.render()
        r = sim.reading()
        tips = {s: r.tools[s].T_world_tip[:3, 3] for s in ("left", "right")}
        px = TipProjector(sim)(tips, 256)
        views = {s: TipView(p.u_px, p.v_px, p.visible, p.px_per_m) for s, p in px.items()}
        ctx = FrameContext(
            frame.t_exposure_s, tips, r.T_world_camera, 90.0, {"left": 0, "right": 0}, views
        )
        calls = []
        real = est.model.estimate_batch
        est.model.estimate_batch = lambda f, t: calls.append(len(f)) or real(f, t)
        out = est.estimate(frame.image, ctx)
        assert calls == [2]  # both tips in one batch
        for e in out.values():
            assert e.in_view and math.isfinite(e.force_n) and 0.0 <= e.force_n <= 5.0
        away = dict(views, left=views["left"]._replace(u_px=900.0))  # outside the frame
        hidden = dict(views, right=views["right"]._replace(visible=False))  # occluded
        for moved, side in ((away, "left"), (hidden, "right")):
            out2 = est.estimate(frame.image, ctx._replace(tip_views=moved))
            assert math.isnan(out2[side].force_n) and out2[side].withheld
            assert not out2[side].in_view
            other = "right" if side == "left" else "left"
            assert math.isfinite(out2[other].force_n)
        with pytest.raises(ConfigError, match="tip_views"):
            est.estimate(frame.image, ctx._replace(tip_views=None))
    finally:
        sim.close()
