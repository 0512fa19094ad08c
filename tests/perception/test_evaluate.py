"""Evaluation end to end on the tiny trained model: metrics.json, plots, baselines, stress."""

import json
import os

import numpy as np
import pytest

from perception.errors import InvalidConfig
from perception.evaluation.evaluate import EvaluateConfig, evaluate, summarise
from teleop.cli import main as silsim


def test_evaluate_writes_metrics_and_plots(tiny_dataset, trained, tmp_path):
    out = tmp_path / "eval"
    rep = evaluate(
        tiny_dataset,
        trained.checkpoint_path,
        out,
        EvaluateConfig(perturb=True, perturb_max_frames=4, progress=False, threads=1),
    )
    m = json.loads((out / "metrics.json").read_text())
    assert m == rep.metrics
    assert m["split"]["matches_training_split"] is True
    assert m["n_frames"] == 16
    # the test MAE recorded at training equals the evaluation's (same frames, same model)
    assert m["cnn"]["regression"]["mae"] == pytest.approx(trained.test_mae_n, abs=0.05)
    assert [r["model"] for r in m["table"]] == ["cnn", "linear", "polynomial2"]
    assert len(m["perturbations"]) == 15
    assert {r["kind"] for r in m["perturbations"]} == {
        "smoke",
        "blood",
        "glare",
        "occlusion",
        "motion_blur",
    }
    for name in (
        "pred_vs_true",
        "calibration",
        "bland_altman",
        "per_bin_error",
        "residual_time",
        "perturbations",
    ):
        assert os.path.getsize(out / f"{name}.png") > 1000
    assert set(m["cnn"]["crossing_lag"]) == {"3.0", "4.5"}
    # as the interface shows it: every withheld frame warns, Red estimates among them
    w, bands = m["warning_bands"], m["cnn"]["bands"]
    warned = w["false_warning"]["k"] + w["miss_red"]["n"] - w["miss_red"]["k"]
    assert warned == round(m["withheld_fraction"] * m["n_frames"])
    assert w["miss_red"]["n"] == bands["miss_red"]["n"]
    assert warned >= sum(row[2] for row in bands["confusion"])
    assert all("miss_red_unwarned" in r for r in m["perturbations"])


def test_summarise_perfect_estimate():
    t = np.tile(np.arange(10) / 6.0, 2)
    y = np.r_[np.linspace(0, 5, 10), np.linspace(0, 4, 10)]
    seq = np.array(["a"] * 10 + ["b"] * 10)
    s = summarise(t, y, y.copy(), seq, seq)
    assert s["regression"].mae == 0 and s["regression"].r2 == 1
    assert s["bands"].miss_red.rate == 0 and s["bands"].false_red.rate == 0
    assert s["crossing_lag"]["3.0"].lags_s == [0.0, 0.0]
    assert s["cross_correlation"]["median_lag_s"] == 0.0
    assert s["calibration"].slope == pytest.approx(1.0)


def test_summarise_follows_each_instrument_of_a_sequence_as_its_own_series():
    """Robot view: one sequence, both tools at the same times (left presses, right hovers,
    rows interleaved). Lags and crossings follow each tool; the sequence stays the unit."""
    t = np.repeat(np.arange(12) / 6.0, 2)
    left = np.array([0, 0, 1, 2, 3.5, 4.8, 3.5, 2, 1, 0, 0, 0.0])  # a press, held briefly
    y = np.ravel(np.column_stack([left, np.zeros(12)]))
    p = np.ravel(np.column_stack([np.r_[0.0, left[:-1]], np.zeros(12)]))  # one frame late
    seq = np.array(["a"] * 24)
    track = np.array(["a/left", "a/right"] * 12)
    s = summarise(t, y, p, seq, track)
    assert set(s["cross_correlation"]["per_track"]) == {"a/left", "a/right"}
    assert s["crossing_lag"]["3.0"].lags_s == [pytest.approx(1 / 6.0)]
    assert s["cross_correlation"]["median_lag_s"] == pytest.approx(1 / 6.0)
    assert s["median_across_sequences"]["n_sequences"] == 1


def test_cli_evaluate_json(tiny_dataset, trained, tmp_path, capsys):
    rc = silsim(
        [
            "evaluate",
            "--data",
            str(tiny_dataset),
            "--model",
            trained.checkpoint_path,
            "--out",
            str(tmp_path / "e"),
            "--json",
            "--quiet",
            "--no-baselines",
            "--threads",
            "1",
        ]
    )
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["table"][0]["model"] == "cnn"
    red_frames = json.loads(open(out["metrics"]).read())["cnn"]["bands"]["miss_red"]["n"]
    assert out["depth_oracle"]["mae_n"] < 0.05
    assert out["depth_oracle"]["miss_red"]["n"] == red_frames
    assert out["warning_bands"]["miss_red"]["n"] == red_frames
    with pytest.raises(InvalidConfig):
        EvaluateConfig(part="holdout")
    rc = silsim(
        [
            "evaluate",
            "--data",
            str(tmp_path / "none"),
            "--model",
            trained.checkpoint_path,
            "--out",
            str(tmp_path / "e2"),
        ]
    )
    assert rc == 2


def test_metrics_top_level_regime_and_oracle_floor(tiny_dataset, trained, tmp_path):
    from tests.perception.synthetic import write_synthetic

    cfg = EvaluateConfig(baselines=False, progress=False, threads=1, backend="torch")
    m = evaluate(tiny_dataset, trained.checkpoint_path, tmp_path / "a", cfg).metrics
    assert m["mae_n"] == m["cnn"]["regression"]["mae"] and m["r2"] == m["cnn"]["regression"]["r2"]
    assert m["miss_red"] == m["cnn"]["bands"]["miss_red"]["rate"]
    assert m["false_red"] == m["cnn"]["bands"]["false_red"]["rate"]
    assert m["regime"] == "unknown" and "oracle_floor_mae_n" not in m
    assert m["oracle_floor"]["mae_n"] < 0.05  # one stiffness: depth tells the force
    assert m["oracle_floor"]["miss_red"]["n"] == m["cnn"]["bands"]["miss_red"]["n"]
    ci = m["ci95"]["mae_n"]
    assert ci["low"] <= m["mae_n"] <= ci["high"] and ci["block_s"] == 1.0
    cross = tmp_path / "cross"
    write_synthetic(
        cross, n_sequences=8, frames_per_sequence=8, size_px=48, regime="cross-specimen"
    )
    m = evaluate(cross, trained.checkpoint_path, tmp_path / "b", cfg).metrics
    assert m["regime"] == "cross-specimen"
    assert 0.05 < m["oracle_floor_mae_n"] == m["oracle_floor"]["mae_n"]
    assert m["oracle_floor"]["n_frames"] == m["n_frames"] == 16
    # the target is a bound on this ratio: its interval, both errors from the same blocks
    r = m["ci95"]["floor_ratio"]
    assert r["estimate"] == pytest.approx(m["mae_n"] / m["oracle_floor_mae_n"])
    assert r["low"] <= r["estimate"] <= r["high"]
    assert r["n_blocks"] == m["ci95"]["mae_n"]["n_blocks"]
    # the same ratio resampling whole sequences: one block per test sequence
    w = m["ci95"]["floor_ratio_by_sequence"]
    assert w["estimate"] == pytest.approx(r["estimate"]) and w["low"] <= w["estimate"] <= w["high"]
    assert w["n_blocks"] == len(m["cnn"]["per_sequence"]) < r["n_blocks"]


def test_evaluate_prints_the_cross_specimen_ratio_to_the_floor_with_its_interval(
    trained, tmp_path, capsys
):
    from tests.perception.synthetic import write_synthetic

    cross = tmp_path / "cross"
    write_synthetic(
        cross, n_sequences=8, frames_per_sequence=8, size_px=48, regime="cross-specimen"
    )
    args = ["evaluate", "--data", str(cross), "--model", trained.checkpoint_path, "--quiet"]
    args += ["--no-baselines", "--threads", "1", "--backend", "torch"]
    assert silsim([*args, "--out", str(tmp_path / "a"), "--json"]) == 0
    r = json.loads(capsys.readouterr().out)["floor_ratio"]
    assert r["low"] <= r["estimate"] <= r["high"] and r["level"] == 0.95
    assert silsim([*args, "--out", str(tmp_path / "b")]) == 0
    text = capsys.readouterr().out
    line = f"model MAE / the depth oracle's: {r['estimate']:.2f} x (95 % CI {r['low']:.2f}-"
    assert line in text and "target: <= 1.2 x)" in text
    w = json.loads((tmp_path / "b" / "metrics.json").read_text())["ci95"]
    w = w["floor_ratio_by_sequence"]
    assert f"resampling whole sequences ({w['n_blocks']}, each its own draw): 95 % CI" in text


def test_evaluate_notes_frames_of_another_scene_than_the_model_s(
    tiny_dataset, trained, tmp_path, capsys
):
    """A robot-view model read on bench frames (or the reverse) is out of its distribution:
    the figures stand, and a note on stderr says why they are what they are."""
    import json
    import shutil

    import torch

    data = tmp_path / "bench"
    shutil.copytree(tiny_dataset, data)
    manifest = json.loads((data / "manifest.json").read_text())
    manifest["meta"]["scene"] = "bench"
    (data / "manifest.json").write_text(json.dumps(manifest))
    payload = torch.load(trained.checkpoint_path, map_location="cpu", weights_only=True)
    argv = ["evaluate", "--data", str(data), "--quiet", "--no-baselines", "--threads", "1"]
    for scene, noted in (("bench", False), ("robot", True)):
        payload["training"]["dataset_meta"] = {"scene": scene}
        model = tmp_path / f"{scene}.pt"
        torch.save(payload, model)
        assert silsim([*argv, "--model", str(model), "--out", str(tmp_path / scene)]) == 0
        err = capsys.readouterr().err
        assert ("trained on the robot scene" in err) is noted, err
        got = json.loads((tmp_path / scene / "metrics.json").read_text())["scene"]
        assert got == {"data": "bench", "trained_on": scene}


def test_the_scene_of_a_set_made_before_the_scene_field_comes_from_its_generator():
    """The shipped bench model's training set names no scene: its generator does, so the
    robot-frames note fires for it too."""
    from perception.evaluation.evaluate import recorded_scene
    from perception.model.checkpoint import load_checkpoint
    from perception.runtime.shipped import BENCH_CHECKPOINT, SHIPPED_CHECKPOINT

    bench = load_checkpoint(BENCH_CHECKPOINT).training["dataset_meta"]
    assert "scene" not in bench and recorded_scene(bench) == "bench"
    assert recorded_scene(load_checkpoint(SHIPPED_CHECKPOINT).training["dataset_meta"]) == "robot"
    assert recorded_scene({"generator": "elsewhere"}) is None


def test_a_network_giving_non_finite_outputs_is_named_not_scored(trained, monkeypatch):
    from perception.errors import CheckpointError
    from perception.evaluation import evaluate as E
    from perception.runtime.estimator import ForceEstimator

    est = ForceEstimator.from_checkpoint(trained.checkpoint_path, "torch", mc_samples=0)
    images = [np.full((40, 40, 3), 90, np.uint8)] * 3
    _, sigma, _ = E._predict(est, images, 2, "estimate", False)  # the real network: finite
    assert np.isfinite(sigma).all()
    first_nan = np.array([np.nan, 1.0])  # per batch of 2: the first output NaN
    monkeypatch.setattr(est, "raw", lambda x: (first_nan[: len(x)], np.full(len(x), 0.1)))
    with pytest.raises(CheckpointError, match=r"2 non-finite output\(s\) on 3 crops"):
        E._predict(est, images, 2, "estimate", False)


def test_a_run_that_fails_on_the_way_leaves_its_out_folder_as_it_was(
    tiny_dataset, trained, tmp_path, monkeypatch
):
    from perception.evaluation import evaluate as E

    def interrupted(*args):
        raise KeyboardInterrupt  # Ctrl-C during the stress tests, the longest part

    monkeypatch.setattr(E, "_stress", interrupted)
    cfg = EvaluateConfig(perturb=True, perturb_max_frames=4, progress=False, threads=1)
    fresh, earlier = tmp_path / "fresh", tmp_path / "earlier"
    earlier.mkdir()
    (earlier / "metrics.json").write_text('{"mae_n": 0.1}')
    for out in (fresh, earlier):
        with pytest.raises(KeyboardInterrupt):
            evaluate(tiny_dataset, trained.checkpoint_path, out, cfg)
    assert not fresh.exists()  # no empty folder made by the failed run
    assert os.listdir(earlier) == ["metrics.json"]  # no plots of a run that did not end
    assert (earlier / "metrics.json").read_text() == '{"mae_n": 0.1}'
