"""Inference: guardrails, MC-dropout sigma, ONNX vs torch agreement, bad frames."""

import math
import os

import numpy as np
import pytest

from perception.errors import ImageFormatError, InvalidConfig, NonFiniteFrame, UnknownChoice
from perception.model.checkpoint import load_checkpoint
from perception.runtime.estimator import ForceEstimator
from perception.runtime.guardrails import Band, GuardrailConfig, apply_guardrails, band_of
from tests.perception.synthetic import disc_image, responsive_model


def test_bands():
    assert [band_of(f) for f in (0.0, 2.99, 3.0, 4.49, 4.5, math.nan)] == [
        Band.GREEN,
        Band.GREEN,
        Band.YELLOW,
        Band.YELLOW,
        Band.RED,
        Band.HIGH_UNKNOWN,
    ]


def test_guardrails_clip_and_gate():
    g = GuardrailConfig(sigma_gate_n=0.2)
    e = apply_guardrails(-0.3, 0.05, 1.5, g)
    assert (e.force_n, e.band, e.withheld, e.raw_force_n, e.t_exposure_s) == (
        0.0,
        Band.GREEN,
        False,
        -0.3,
        1.5,
    )
    e = apply_guardrails(7.0, 0.05, 0.0, g)
    assert e.force_n == 5.0 and e.withheld and e.band == Band.HIGH_UNKNOWN
    assert apply_guardrails(4.5, 0.0, 0.0, g).withheld  # >= 4.5 N
    assert not apply_guardrails(4.49, 0.0, 0.0, g).withheld
    assert apply_guardrails(3.2, 0.0, 0.0, g).band == Band.YELLOW
    e = apply_guardrails(1.0, 0.21, 0.0, g)  # sigma above the validation p95
    assert e.withheld and e.band == Band.HIGH_UNKNOWN
    for raw, sigma in ((float("nan"), 0.0), (1.0, float("inf"))):  # Unknown, as a hidden tip
        e = apply_guardrails(raw, sigma, 2.0, g)
        assert e.withheld and e.band == Band.HIGH_UNKNOWN and e.t_exposure_s == 2.0
        assert math.isnan(e.force_n) and math.isnan(e.sigma_n)
    with pytest.raises(InvalidConfig):
        GuardrailConfig(high_force_n=6.0)


def _frames(n, size=48):
    rng = np.random.default_rng(3)
    return [disc_image(f, size, rng, "frontal") for f in np.linspace(0.5, 4.0, n)]


def test_onnx_and_torch_agree(trained):
    ck = trained.checkpoint_path
    onnx = ForceEstimator.from_checkpoint(ck, backend="onnx", seed=1, threads=1)
    torch_ = ForceEstimator.from_checkpoint(ck, backend="torch", seed=1, threads=1)
    assert onnx.backend == "onnx" and torch_.backend == "torch"
    frames = _frames(6)
    a = onnx.estimate_batch(frames, list(range(6)))
    b = torch_.estimate_batch(frames, list(range(6)))
    for x, y in zip(a, b, strict=True):
        assert abs(x.raw_force_n - y.raw_force_n) < 1e-4
        assert abs(x.sigma_n - y.sigma_n) < 1e-4
        assert x.band == y.band and x.withheld == y.withheld
    auto = ForceEstimator.from_checkpoint(ck, threads=1)
    assert auto.backend == "onnx" and auto.fallback_reason == ""


def test_onnx_exports_the_per_crop_normalisation(tmp_path):
    """One network's weights under either normalisation: the exported backbone normalises as
    torch does, so the two backends agree, and per crop is not ImageNet's."""

    from perception.model.checkpoint import save_checkpoint
    from perception.model.network import NetworkConfig

    frames = _frames(4)
    model = responsive_model(frames, NetworkConfig(input_norm="per_crop"))
    read = {}
    for norm in ("per_crop", "imagenet"):
        model.config = NetworkConfig(input_norm=norm)  # the same weights, the other norm
        ck = tmp_path / f"{norm}.pt"
        save_checkpoint(ck, model, 48, 0.1, 8)
        for backend in ("onnx", "torch"):
            est = ForceEstimator.from_checkpoint(ck, backend=backend, seed=1, threads=1)
            read[norm, backend] = [e.raw_force_n for e in est.estimate_batch(frames, range(4))]
    for norm in ("per_crop", "imagenet"):  # float rounding, 100 x in the scaled readout
        assert read[norm, "onnx"] == pytest.approx(read[norm, "torch"], rel=2e-3, abs=1e-3)
    assert read["per_crop", "torch"] != pytest.approx(read["imagenet", "torch"], abs=0.05)


def test_estimate_matches_model_and_has_sigma(trained):
    import torch

    est = ForceEstimator.from_checkpoint(trained.checkpoint_path, backend="torch", threads=1)
    frame = _frames(1)[0]
    e = est.estimate(frame, t_exposure_s=0.25)
    x = torch.from_numpy(frame.transpose(2, 0, 1)[None].astype(np.float32) / 255.0)
    x = torch.nn.functional.interpolate(x, size=32, mode="area")
    with torch.no_grad():
        direct = float(load_checkpoint(trained.checkpoint_path).model(x)[0])
    assert abs(e.raw_force_n - direct) < 2e-2  # cv2 INTER_AREA vs torch area resize
    assert e.sigma_n > 0 and e.t_exposure_s == 0.25
    assert 0.0 <= e.force_n <= 5.0


def test_bad_frames_never_estimated(trained):
    est = ForceEstimator.from_checkpoint(trained.checkpoint_path, backend="torch", threads=1)
    nan = np.full((48, 48, 3), 0.5, np.float32)
    nan[0, 0, 0] = np.nan
    with pytest.raises(NonFiniteFrame, match="frame 0"):
        est.estimate(nan, 0.0)
    with pytest.raises(ImageFormatError):
        est.estimate(np.zeros((48, 48), np.uint8), 0.0)
    with pytest.raises(ImageFormatError, match="int32"):
        est.estimate(np.zeros((48, 48, 3), np.int32), 0.0)
    with pytest.raises(UnknownChoice, match="auto, onnx, onnx-int8, torch"):
        ForceEstimator.from_checkpoint(trained.checkpoint_path, backend="tensorrt")


def test_head_engines_agree_and_seeded():
    import torch

    from perception.model.network import ForceRegressor
    from perception.runtime.uncertainty import head_weights, mc_head

    torch.manual_seed(0)
    w = head_weights(ForceRegressor())
    emb = np.random.default_rng(0).random((3, 1280), dtype=np.float32)
    a = mc_head(emb, w, 8, np.random.default_rng(4), "numpy")
    b = mc_head(emb, w, 8, np.random.default_rng(4), "torch")
    assert np.allclose(a.force_n, b.force_n, atol=1e-5)
    assert np.allclose(a.sigma_n, b.sigma_n, atol=1e-5)
    assert (a.sigma_n > 0).all()
    assert np.array_equal(mc_head(emb, w, 0, np.random.default_rng(0)).sigma_n, np.zeros(3))
    with pytest.raises(UnknownChoice, match="numpy, torch"):
        mc_head(emb, w, 8, np.random.default_rng(4), "cuda")


def test_onnx_cache_name_is_stable_across_processes(tmp_path):
    import subprocess
    import sys

    code = (
        "import os, perception.runtime.estimator as e; os.access = lambda *a, **k: False; "
        f"print(e.onnx_path_for({str(tmp_path / 'ro' / 'model.pt')!r}))"
    )
    names = {
        subprocess.run(
            [sys.executable, "-c", code],
            capture_output=True,
            text=True,
            check=True,
            env={**os.environ, "PYTHONHASHSEED": seed},
        ).stdout.strip()
        for seed in ("1", "2")
    }
    assert len(names) == 1  # a read-only checkpoint folder: one temp export, reused
    assert not names.pop().startswith(str(tmp_path))


def test_a_call_from_another_thread_equals_the_main_threads():
    """torch's pool sizes are per thread: a thread that never set them ran the head's GEMM on
    every core and rounded differently; the estimator sizes them on each calling thread."""
    import threading

    from perception.runtime.shipped import SHIPPED_CHECKPOINT

    batch = np.random.default_rng(0).random((2, 3, 64, 64), dtype=np.float32)
    here = ForceEstimator.from_checkpoint(SHIPPED_CHECKPOINT, "auto", seed=5).raw(batch)
    other = ForceEstimator.from_checkpoint(SHIPPED_CHECKPOINT, "auto", seed=5)
    out = {}
    t = threading.Thread(target=lambda: out.setdefault("raw", other.raw(batch)))
    t.start()
    t.join(120.0)
    np.testing.assert_array_equal(out["raw"][0], here[0])
    np.testing.assert_array_equal(out["raw"][1], here[1])


def test_the_test_time_mirror_reads_the_mean_embedding_of_a_crop_and_its_mirror(tmp_path):
    import torch

    from perception.errors import CheckpointMismatch
    from perception.model.checkpoint import save_checkpoint
    from perception.model.network import NetworkConfig
    from perception.runtime.preprocess import preprocess_frame
    from perception.runtime.uncertainty import mc_head

    frames = _frames(3)
    frames[0] = frames[0].copy()
    frames[0][:, :20] = (255, 0, 0)  # red on the left only: not its own mirror
    model = responsive_model(frames, NetworkConfig())
    save_checkpoint(tmp_path / "plain.pt", model, 48, 0.1, 8)
    save_checkpoint(tmp_path / "mirror.pt", model, 48, 0.1, 8, test_time_mirror=True)
    plain = ForceEstimator.from_checkpoint(tmp_path / "plain.pt", backend="torch", threads=1)
    mirrored = ForceEstimator.from_checkpoint(tmp_path / "mirror.pt", backend="torch", threads=1)
    assert not plain.checkpoint.test_time_mirror and mirrored.checkpoint.test_time_mirror
    x = np.stack([preprocess_frame(f, plain.size_px) for f in frames])
    e, e_mirror = plain.embed(x), plain.embed(np.ascontiguousarray(x[..., ::-1]))
    assert np.abs(e - e_mirror).max() > 0.5  # the mirror changes what the net sees
    # within float rounding: torch's kernels round a batch of 6 unlike one of 3
    assert mirrored.embed(x) == pytest.approx(0.5 * (e + e_mirror), rel=1e-3, abs=5e-3)
    symmetric = np.ascontiguousarray(x[:1] + x[:1, ..., ::-1]) / 2
    assert mirrored.embed(symmetric) == pytest.approx(plain.embed(symmetric), rel=1e-3, abs=5e-3)
    got = mirrored.estimate_batch(frames, [0.0, 0.1, 0.2])
    direct = mc_head(0.5 * (e + e_mirror), plain.head, 0, np.random.default_rng(0), "torch")
    assert [g.raw_force_n for g in got] == pytest.approx(direct.force_n.tolist(), abs=0.05)
    assert [g.raw_force_n for g in got] != pytest.approx(
        [g.raw_force_n for g in plain.estimate_batch(frames, [0.0, 0.1, 0.2])], abs=0.5
    )
    payload = torch.load(tmp_path / "plain.pt", map_location="cpu", weights_only=True)
    del payload["test_time_mirror"]  # a checkpoint written before the field: off
    torch.save(payload, tmp_path / "old.pt")
    assert load_checkpoint(tmp_path / "old.pt").test_time_mirror is False
    payload["test_time_mirror"] = "yes"
    torch.save(payload, tmp_path / "bad.pt")
    with pytest.raises(CheckpointMismatch, match="test_time_mirror"):
        load_checkpoint(tmp_path / "bad.pt")


def test_the_loops_cnn_passes_the_test_time_mirror_choice_on(tmp_path):
    from perception.model.checkpoint import save_checkpoint
    from perception.model.network import NetworkConfig
    from teleop.estimators.factory import make_estimator

    model = responsive_model(_frames(3), NetworkConfig())
    save_checkpoint(tmp_path / "m.pt", model, 48, 0.1, 8, test_time_mirror=True)
    assert make_estimator("cnn", checkpoint=tmp_path / "m.pt").model.test_time_mirror
    live = make_estimator("cnn", checkpoint=tmp_path / "m.pt", test_time_mirror=False)
    assert live.model.test_time_mirror is False  # uncalibrated: reads either way
