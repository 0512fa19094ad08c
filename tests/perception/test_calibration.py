"""Calibrated uncertainty: conformal coverage, the gate on large errors, OOD, the checkpoint."""

import math
import os

import numpy as np
import pytest

from perception.errors import CheckpointError, InvalidConfig, UnknownChoice
from perception.evaluation.calibrate import (
    calibrate_checkpoint,
    conformal_quantile,
    fit_calibration,
    gate_report,
)
from perception.runtime.calibrated import CUES, CalibratedUncertainty


def _synthetic(rng, n, d=16):
    """15 % of frames lie off the training cloud and err by ~0.8 N, the rest by ~0.05 N; the
    MC spread does not tell them apart (as on out-of-distribution frames). Estimates around a
    2 N truth: (embeddings, MC sigma, estimate, error)."""
    emb = rng.normal(size=(n, d))
    hard = rng.random(n) < 0.15
    emb[hard, :4] += 4.0  # 8 standard deviations off the cloud
    err = rng.normal(size=n) * np.where(hard, 0.8, 0.05)
    sigma = 0.05 + 0.01 * rng.random(n)
    return emb, sigma, 2.0 + err, err


def _growing_with_force(rng, n, d=16):
    """In-distribution frames whose error grows with the force read (a regressor's top range):
    0.02 N at 0 N, ~0.4 N at 4 N; neither the MC spread nor the embedding tells them apart."""
    truth = rng.uniform(0.0, 4.5, n)
    err = rng.normal(size=n) * (0.02 + 0.1 * truth)
    return rng.normal(size=(n, d)), 0.05 + 0.01 * rng.random(n), truth + err, err


def test_conformal_quantile():
    s = np.arange(1, 10, dtype=float)  # n = 9, level 0.9: the ceil(10 * 0.9) = 9th smallest
    assert conformal_quantile(s, 0.9) == 9.0
    assert conformal_quantile(s, 0.5) == 5.0
    assert math.isinf(conformal_quantile(s[:3], 0.9))  # too few to certify 90 %


def test_coverage_holds_on_fresh_data_and_the_gate_catches_large_errors():
    rng = np.random.default_rng(0)
    train = rng.normal(size=(3000, 16))
    cal = fit_calibration(train, _synthetic(rng, 1500), _synthetic(rng, 1500), level=0.9,
                          components=8)  # fmt: skip
    emb, mc, p, err = _synthetic(rng, 4000)
    sigma = cal.sigma_n(emb, mc, p)
    assert np.mean(np.abs(err) <= cal.z * sigma) == pytest.approx(0.9, abs=0.02)
    assert cal.coef[1] > 0  # the distance cue carries the error scale, not the MC spread
    rep = gate_report(p, sigma, np.full(len(p), 2.0), cal.sigma_gate_n, cal.z, 0.9, 0.5)
    assert rep.coverage == pytest.approx(0.9, abs=0.02)
    assert rep.n_error_above_tolerance > 200 and rep.caught.rate >= 0.95
    assert rep.withheld_share < 0.2  # mostly the hard 15 %
    far = cal.sigma_n(np.full((1, 16), 30.0), np.array([0.05]), np.array([2.0]))  # unlike training
    assert far[0] == pytest.approx(10 * cal.sigma_gate_n)
    back = CalibratedUncertainty.from_payload(cal.to_payload())
    np.testing.assert_allclose(back.sigma_n(emb[:5], mc[:5], p[:5]), sigma[:5])


def test_the_out_of_distribution_cut_flags_one_percent_of_fresh_in_distribution_frames():
    """The cut is the calibration frames' conformal 99 % distance, so ~1 % of fresh frames of
    the same distribution lie beyond it (withheld), and a frame beyond is withheld while one
    inside is not; an extreme training embedding (in-sample: the components were fitted on
    it) does not widen it; at a false-alarm share of 0 the cut is the farthest frame."""
    rng = np.random.default_rng(1)
    train = rng.normal(size=(3000, 16))
    train[0] = 40.0
    fit, part = _growing_with_force(rng, 2000), _growing_with_force(rng, 2000)
    cal = fit_calibration(train, fit, part, components=8)
    far = cal.cues(*part[:3])[:, 1]
    assert cal.ood_distance == pytest.approx(conformal_quantile(far, 0.99))
    emb, mc, p, _ = _growing_with_force(rng, 20000)
    flagged = np.isclose(cal.sigma_n(emb, mc, p), 10 * cal.sigma_gate_n)
    assert np.mean(flagged) == pytest.approx(0.01, abs=0.004)
    k = int(np.argmin(np.abs(far - 0.9 * cal.ood_distance)))
    emb, mc, p = part[0][k : k + 1], part[1][k : k + 1], part[2][k : k + 1]
    inside = cal.sigma_n(emb, mc, p)[0]
    beyond = cal.sigma_n(emb * 1.3 - 0.3 * cal.mean, mc, p)[0]  # 1.3 x as far from the mean
    assert inside < 10 * cal.sigma_gate_n and beyond == pytest.approx(10 * cal.sigma_gate_n)
    strict = fit_calibration(train, fit, part, components=8, ood_false_alarm=0.0)
    assert strict.ood_distance == pytest.approx(far.max())
    with pytest.raises(InvalidConfig, match="ood_false_alarm"):
        fit_calibration(train, fit, part, components=8, ood_false_alarm=0.5)


_SPREAD = np.r_[np.full(8, 2.0), np.full(8, 0.5)]  # the training cloud's principal axes first


def _clean(rng, n):
    """Frames of the training cloud, all read to within ~0.05 N of a 2 N truth."""
    err = rng.normal(size=n) * 0.05
    return rng.normal(size=(n, 16)) * _SPREAD, 0.05 + 0.01 * rng.random(n), 2.0 + err, err


def _nuisance_copies(part, rng):
    """The same frames under a nuisance: their embedding moved off the training cloud's
    principal subspace (the residual cue sees it, the Mahalanobis distance in the subspace
    does not), and an error of ~0.9 N that the clean frames never show."""
    emb, sigma, p, err = part
    shifted = emb.copy()
    shifted[:, 8:] += 1.5
    extra = rng.normal(size=len(p)) * 0.9
    return shifted, sigma, p + extra, err + extra


def test_fitting_on_nuisance_copies_teaches_the_gate_what_a_nuisance_does():
    """A gate fitted on clean frames only shows nearly every nuisance-made error (no clean
    frame taught the residual cue to mean error); fitted on the clean frames and their
    nuisance copies it withholds them and still shows most clean frames. The out-of-
    distribution cut reads only the first `ood_frames` calibration frames (the clean ones)."""
    rng = np.random.default_rng(5)
    train = rng.normal(size=(3000, 16)) * _SPREAD
    fit, part = _clean(rng, 2000), _clean(rng, 2000)
    union = [tuple(np.concatenate([a, b]) for a, b in zip(x, _nuisance_copies(x, rng), strict=True))
             for x in (fit, part)]  # fmt: skip
    clean = fit_calibration(train, fit, part, components=8)
    both = fit_calibration(train, *union, components=8, ood_frames=2000)
    emb, mc, p, err = _nuisance_copies(_clean(rng, 4000), rng)
    fresh = _clean(rng, 4000)
    caught, shown = {}, {}
    for name, cal in (("clean", clean), ("both", both)):
        rep = gate_report(p, cal.sigma_n(emb, mc, p), p - err, cal.sigma_gate_n, cal.z, 0.9, 0.5)
        caught[name] = rep.caught_by_sigma.rate
        e, m, q, r = fresh
        shown[name] = 1 - gate_report(q, cal.sigma_n(e, m, q), q - r, cal.sigma_gate_n, cal.z,
                                      0.9, 0.5).withheld_share  # fmt: skip
    assert caught["clean"] < 0.1 and caught["both"] >= 0.95
    assert shown["clean"] > 0.95 and shown["both"] > 0.9
    far = clean.cues(*part[:3])[:, 1]
    assert both.ood_distance == pytest.approx(conformal_quantile(far, 0.99))
    first = fit_calibration(train, fit, part, components=8, ood_frames=100)
    assert first.ood_distance == pytest.approx(conformal_quantile(far[:100], 0.99))


def test_the_estimate_cue_gates_the_top_range_and_shows_the_rest():
    """Errors that grow with the force: the estimate carries the scale, so the gate withholds
    the high readings and shows the low ones, where a gate on the other cues alone must
    withhold nearly everything to catch the same errors."""
    rng = np.random.default_rng(2)
    train = rng.normal(size=(3000, 16))
    fit, cal_part = _growing_with_force(rng, 3000), _growing_with_force(rng, 3000)
    emb, mc, p, err = _growing_with_force(rng, 6000)
    y = p - err
    withheld = {}
    for cues in (("mc_sigma_n", "mahalanobis", "residual"), CUES):
        cal = fit_calibration(train, fit, cal_part, 0.9, cues=cues, components=8)
        rep = gate_report(p, cal.sigma_n(emb, mc, p), y, cal.sigma_gate_n, cal.z, 0.9, 0.5)
        assert rep.caught.rate >= 0.9 and rep.coverage == pytest.approx(0.9, abs=0.03)
        withheld[len(cues)] = rep.withheld_share
    assert cal.coef[CUES.index("force_n")] > 0
    assert withheld[3] > 0.8 and withheld[4] < 0.6  # the same catch, far fewer withheld


def test_three_cue_parameters_load_with_no_weight_on_the_estimate():
    rng = np.random.default_rng(3)
    train = rng.normal(size=(1000, 16))
    cal = fit_calibration(train, _synthetic(rng, 800), _synthetic(rng, 800), cues=CUES[:3],
                          components=8)  # fmt: skip
    old = cal.to_payload()
    old.update(method="conformal-cues/1", coef=old["coef"][:3], cue_scale=old["cue_scale"][:3])
    back = CalibratedUncertainty.from_payload(old)
    emb, mc, p, _ = _synthetic(rng, 50)
    np.testing.assert_allclose(back.sigma_n(emb, mc, p), cal.sigma_n(emb, mc, 5.0 * p))
    with pytest.raises(CheckpointError, match="4 values"):
        CalibratedUncertainty.from_payload({**old, "method": "conformal-cues/2"})


def test_bad_calibration_options_and_payloads():
    rng = np.random.default_rng(1)
    part = _synthetic(rng, 50)
    with pytest.raises(InvalidConfig, match="level"):
        fit_calibration(part[0], part, part, level=1.0)
    with pytest.raises(UnknownChoice, match="mahalanobis"):
        fit_calibration(part[0], part, part, cues=("depth",))
    with pytest.raises(CheckpointError, match="unknown uncertainty method"):
        CalibratedUncertainty.from_payload({"method": "ensemble/9"})
    with pytest.raises(CheckpointError, match="malformed"):
        CalibratedUncertainty.from_payload({"method": "conformal-cues/1", "mean": [0.0]})


def test_calibrated_checkpoint_drives_the_estimator_and_evaluation(tiny_dataset, trained, tmp_path):
    from perception.evaluation.evaluate import EvaluateConfig, evaluate
    from perception.runtime.estimator import ForceEstimator

    out = str(tmp_path / "cal.pt")
    with pytest.raises(InvalidConfig, match="calibration frames"):  # 8 frames can't certify 90 %
        calibrate_checkpoint(trained.checkpoint_path, str(tiny_dataset), out, progress=False)
    res = calibrate_checkpoint(
        trained.checkpoint_path, str(tiny_dataset), out, level=0.8, progress=False
    )
    assert res["val_frames_fit"] + res["val_frames_calibrate"] == 16
    loose = calibrate_checkpoint(trained.checkpoint_path, str(tiny_dataset), str(tmp_path / "l.pt"),
                                 level=0.8, progress=False, ood_false_alarm=0.3)  # fmt: skip
    assert loose["ood_distance"] < res["ood_distance"]  # 8 frames: 1 % falls back to the farthest
    est = ForceEstimator.from_checkpoint(out, backend="torch", threads=1)
    assert est.calibrated is not None
    assert est.guardrails.sigma_gate_n == pytest.approx(est.calibrated.sigma_gate_n)
    assert est.calibrated.sigma_gate_n <= 0.5 / est.calibrated.z + 1e-12  # never past tolerance
    cfg = EvaluateConfig(baselines=False, progress=False, threads=1, backend="torch",
                         ood_data=str(tiny_dataset))  # fmt: skip
    m = evaluate(tiny_dataset, out, tmp_path / "e", cfg).metrics
    u = m["uncertainty"]
    assert u["method"] == "conformal-cues/2"
    assert u["held_out"]["n"] == 16 and 0.0 <= u["held_out"]["coverage"] <= 1.0
    assert u["ood"]["gate"]["n"] == 64


def test_training_with_calibration_keeps_its_half_out_of_model_selection(tmp_path):
    from perception.data.dataset import load_dataset
    from perception.model.checkpoint import load_checkpoint
    from perception.runtime.estimator import ForceEstimator
    from perception.training.train import TrainConfig, train
    from tests.perception.synthetic import write_synthetic

    root = tmp_path / "d"
    write_synthetic(root, n_sequences=12, frames_per_sequence=10, size_px=48)  # val: 2 x 12
    cfg = TrainConfig(input_size_px=32, epochs=1, batch_size=8, augment=False, threads=1,
                      calibrate=True, calibration_level=0.8)  # fmt: skip
    res = train(root, tmp_path / "m.pt", cfg, progress=False)
    ck = load_checkpoint(res.checkpoint_path)
    sp = ck.training["split"]
    assert len(sp["calibration_sequences"]) == 1 and ck.training["frames"]["val"] == 10
    assert not set(sp["calibration_sequences"]) & set(sp["test_sequences"])
    ds = load_dataset(root)
    assert {r.sequence_id for r in ds.records} >= set(sp["calibration_sequences"])
    assert ck.uncertainty["method"] == "conformal-cues/2" and ck.uncertainty["level"] == 0.8
    assert ForceEstimator(ck, backend="torch", threads=1).calibrated is not None
    # a later recalibration cuts the same halves: its calibration half never chose the model
    res = calibrate_checkpoint(res.checkpoint_path, str(root), str(tmp_path / "re.pt"),
                               level=0.8, progress=False)  # fmt: skip
    assert res["calibration_sequences"] == sp["calibration_sequences"]
    assert res["val_frames_fit"] == ck.training["frames"]["val"] == 10


def test_the_command_line_reports_a_user_error_in_one_line(trained, tiny_dataset, tmp_path, capsys):
    from perception.evaluation.calibrate import main

    out = str(tmp_path / "c.pt")
    missing = str(tmp_path / "none.pt")
    assert main(["--model", missing, "--data", str(tiny_dataset), "--out", out]) == 2
    assert "file does not exist" in capsys.readouterr().err
    args = ["--model", trained.checkpoint_path, "--data", str(tiny_dataset), "--out", out]
    assert main([*args, "--level", "0.8", "--ood-false-alarm", "0.7", "--json"]) == 2
    err = capsys.readouterr().err
    assert "ood_false_alarm" in err and "[0, 0.5)" in err and "Traceback" not in err


def _responsive_checkpoint(tiny_dataset, tmp_path) -> tuple[str, str]:
    """(data, checkpoint): an uncalibrated 48 px network whose readout varies with the crop
    (a two-epoch net's barely does, so a mirror would not show)."""
    from perception.data.dataset import load_dataset
    from perception.model.checkpoint import save_checkpoint
    from perception.model.network import NetworkConfig
    from tests.perception.synthetic import responsive_model

    ds = load_dataset(tiny_dataset)
    model = responsive_model([ds.image(i) for i in range(0, 64, 4)], NetworkConfig())
    src = str(tmp_path / "src.pt")
    save_checkpoint(src, model, 48, 0.1, 8)
    return str(tiny_dataset), src


def test_a_calibration_with_the_test_time_mirror_fits_on_it_and_writes_it(tiny_dataset, tmp_path):
    from perception.evaluation.calibrate import main
    from perception.model.checkpoint import load_checkpoint

    data, src = _responsive_checkpoint(tiny_dataset, tmp_path)
    kept_path, on = str(tmp_path / "k.pt"), str(tmp_path / "on.pt")
    kept = calibrate_checkpoint(src, data, kept_path, level=0.8, progress=False)
    argv = ["--model", src, "--data", data, "--out", on, "--level", "0.8", "--json"]
    assert main([*argv, "--test-time-mirror", "on"]) == 0
    assert kept["test_time_mirror"] is False and not load_checkpoint(kept_path).test_time_mirror
    assert load_checkpoint(on).test_time_mirror is True
    # fitted on the mirrored embeddings, whose mean is not the plain ones'
    mean_on = np.asarray(load_checkpoint(on).uncertainty["mean"])
    mean_kept = np.asarray(load_checkpoint(kept_path).uncertainty["mean"])
    assert np.abs(mean_on - mean_kept).max() > 0.05
    back = calibrate_checkpoint(on, data, str(tmp_path / "b.pt"), level=0.8, progress=False)
    assert back["test_time_mirror"] is True  # without the option the input's is kept


def test_a_calibration_with_nuisance_copies_fits_on_twice_the_frames(tiny_dataset, tmp_path):
    from perception.evaluation.calibrate import main
    from perception.model.checkpoint import load_checkpoint

    data, src = _responsive_checkpoint(tiny_dataset, tmp_path)
    plain = calibrate_checkpoint(src, data, str(tmp_path / "p.pt"), level=0.8, progress=False)
    out = str(tmp_path / "n.pt")
    assert main(["--model", src, "--data", data, "--out", out, "--level", "0.8", "--json",
                 "--nuisance-copies"]) == 0  # fmt: skip
    n = load_checkpoint(out).uncertainty
    assert n["nuisance_copies"] is True and not plain["nuisance_copies"]
    # the copies double both halves; the out-of-distribution cut reads the clean frames only
    assert n["ood_distance"] == pytest.approx(plain["ood_distance"])
    assert n["q"] != pytest.approx(plain["q"])


def test_the_estimator_draws_no_dropout_when_the_calibrated_sigma_does_not_read_it(
    tiny_dataset, trained, tmp_path
):
    import torch

    from perception.runtime.estimator import ForceEstimator
    from tests.perception.synthetic import disc_image

    reads = str(tmp_path / "reads.pt")
    calibrate_checkpoint(trained.checkpoint_path, str(tiny_dataset), reads, level=0.8,
                         progress=False, cues=("mc_sigma_n", "mahalanobis"))  # fmt: skip
    payload = torch.load(reads, map_location="cpu", weights_only=True)
    assert payload["uncertainty"]["coef"][0] > 0  # this fit weighs the MC spread
    est = ForceEstimator.from_checkpoint(reads, backend="torch", threads=1)
    assert est.calibrated.reads_mc_sigma and est.mc_draws == est.mc_samples == 8
    payload["uncertainty"]["coef"][0] = 0.0  # a fit that gives it no weight
    blind = str(tmp_path / "blind.pt")
    torch.save(payload, blind)
    skip = ForceEstimator.from_checkpoint(blind, backend="torch", threads=1)
    assert not skip.calibrated.reads_mc_sigma and skip.mc_draws == 0
    drawn = ForceEstimator.from_checkpoint(blind, backend="torch", threads=1)
    drawn.mc_draws = 8  # as before: drawn, then weighed by zero
    rng = np.random.default_rng(5)
    x = np.stack([disc_image(f, 48, rng, "frontal") for f in (0.5, 2.0, 4.0)])
    batch = skip.prepare(list(x))
    (f0, s0), (f1, s1) = skip.raw(batch), drawn.raw(batch)
    assert f0 == pytest.approx(f1, abs=1e-6) and s0 == pytest.approx(s1, abs=1e-9)


def test_a_mirrored_calibration_keeps_the_reading_without_it_for_the_live_loop(
    tiny_dataset, tmp_path
):
    from perception.data.dataset import load_dataset
    from perception.errors import CheckpointError
    from perception.model.checkpoint import load_checkpoint
    from perception.runtime.estimator import ForceEstimator

    data, src = _responsive_checkpoint(tiny_dataset, tmp_path)
    ds = load_dataset(tiny_dataset)
    plain, mirrored = str(tmp_path / "plain.pt"), str(tmp_path / "mirrored.pt")
    calibrate_checkpoint(src, data, plain, level=0.8, progress=False)
    with pytest.raises(CheckpointError, match="not calibrated with the test-time mirror"):
        ForceEstimator.from_checkpoint(plain, backend="torch", test_time_mirror=True)
    calibrate_checkpoint(plain, data, mirrored, level=0.8, progress=False, test_time_mirror=True)
    ck = load_checkpoint(mirrored)
    assert ck.uncertainty_unmirrored == load_checkpoint(plain).uncertainty  # kept
    assert ck.uncertainty != ck.uncertainty_unmirrored  # and the mirrored one fitted anew
    default = ForceEstimator(ck, backend="torch")
    live = ForceEstimator(ck, backend="torch", test_time_mirror=False)
    as_plain = ForceEstimator(load_checkpoint(plain), backend="torch")
    assert default.test_time_mirror and not live.test_time_mirror
    assert live.calibrated.to_payload() == as_plain.calibrated.to_payload()
    assert live.calibrated.to_payload() != default.calibrated.to_payload()
    x = as_plain.prepare([ds.image(i) for i in range(4)])
    (f_live, s_live), (f_plain, s_plain) = live.raw(x), as_plain.raw(x)
    assert f_live == pytest.approx(f_plain) and s_live == pytest.approx(s_plain)
    again = str(tmp_path / "again.pt")  # a mirrored input keeps its reading without it
    calibrate_checkpoint(mirrored, data, again, level=0.8, progress=False)
    assert load_checkpoint(again).uncertainty_unmirrored == ck.uncertainty_unmirrored
    off = str(tmp_path / "off.pt")  # back to plain: nothing to keep
    calibrate_checkpoint(mirrored, data, off, level=0.8, progress=False, test_time_mirror=False)
    assert load_checkpoint(off).uncertainty_unmirrored == {}
    bare = str(tmp_path / "bare.pt")  # mirrored from an uncalibrated input: no live reading
    calibrate_checkpoint(src, data, bare, level=0.8, progress=False, test_time_mirror=True)
    with pytest.raises(CheckpointError, match="--test-time-mirror off"):
        ForceEstimator.from_checkpoint(bare, backend="torch", test_time_mirror=False)


def test_evaluate_reads_a_mirrored_checkpoint_either_way(tiny_dataset, tmp_path, capsys):
    from perception.evaluation.evaluate import EvaluateConfig, evaluate
    from teleop.cli import main as silsim

    data, src = _responsive_checkpoint(tiny_dataset, tmp_path)
    plain = str(tmp_path / "plain.pt")
    calibrate_checkpoint(src, data, plain, level=0.8, progress=False)
    mirrored = str(tmp_path / "mirrored.pt")
    calibrate_checkpoint(plain, data, mirrored, level=0.8, progress=False, test_time_mirror=True)
    cfg = dict(baselines=False, progress=False, threads=1, backend="torch")
    read = {
        m: evaluate(data, mirrored, tmp_path / str(m), EvaluateConfig(**cfg, test_time_mirror=m))
        for m in (None, False)
    }
    assert read[None].metrics["test_time_mirror"] is True
    assert read[False].metrics["test_time_mirror"] is False
    assert read[False].metrics["mae_n"] != pytest.approx(read[None].metrics["mae_n"], rel=1e-3)
    as_plain = evaluate(data, plain, tmp_path / "p", EvaluateConfig(**cfg)).metrics
    assert read[False].metrics["mae_n"] == pytest.approx(as_plain["mae_n"])
    argv = ["evaluate", "--data", data, "--model", plain, "--out", str(tmp_path / "x"), "--quiet"]
    assert silsim([*argv, "--no-baselines", "--test-time-mirror", "on"]) == 2
    err = capsys.readouterr().err
    assert "not calibrated with the test-time mirror" in err and "Traceback" not in err


def test_compare_measures_every_method_on_every_set(tiny_dataset, trained, tmp_path):
    """`calibrate --compare`: each method's coverage, withheld share and catch on the held-out
    frames, each middle-level stress and another data set's frames; a missing other data set
    is refused before the fit."""
    from perception.errors import DatasetNotFound
    from perception.evaluation.calibrate import METHODS, compare_methods

    model, data = trained.checkpoint_path, str(tiny_dataset)
    with pytest.raises(DatasetNotFound):
        compare_methods(model, data, 0.8, perturb_frames=4, ood_data=str(tmp_path / "x"),
                        progress=False)  # fmt: skip
    res = compare_methods(model, data, 0.8, perturb_frames=4, ood_data=data, progress=False)
    assert set(res["methods"]) == {"mc_p95", *METHODS}
    for name, sets in res["methods"].items():
        assert {"held_out", "ood"} <= set(sets) and any(k.startswith("stress_") for k in sets)
        assert name == "mc_p95" or sets.pop("params")["q"] > 0  # each fit's own factor
        for report in sets.values():
            assert 0.0 <= report.coverage <= 1.0 and 0.0 <= report.withheld_share <= 1.0, name
            assert report.n > 0 and report.caught.k <= report.n_error_above_tolerance


def test_a_second_recording_joins_the_calibration_half(tiny_dataset, tmp_path, capsys):
    from perception.evaluation.calibrate import main
    from perception.model.checkpoint import load_checkpoint
    from tests.perception.synthetic import write_synthetic

    data, src = _responsive_checkpoint(tiny_dataset, tmp_path)
    more = tmp_path / "more"
    write_synthetic(more, n_sequences=4, frames_per_sequence=8, size_px=48, seed=1)
    with pytest.raises(InvalidConfig, match="calibration frames"):  # 8 frames can't certify 90 %
        calibrate_checkpoint(src, data, str(tmp_path / "a.pt"), progress=False)
    out = str(tmp_path / "m.pt")
    res = calibrate_checkpoint(src, data, out, progress=False, calibration_data=str(more))
    alone = calibrate_checkpoint(src, data, str(tmp_path / "p.pt"), level=0.8, progress=False)
    assert alone["val_frames_calibrate"] == 8 and res["val_frames_calibrate"] == 8 + 32
    assert res["val_frames_fit"] == alone["val_frames_fit"]  # the cue model's half is unchanged
    # its sequences are named after its folder: their ids repeat the split's
    assert len(res["calibration_sequences"]) == 1 + 4
    assert sum(s.startswith("more/") for s in res["calibration_sequences"]) == 4
    assert load_checkpoint(out).uncertainty["level"] == 0.9
    copied = calibrate_checkpoint(src, data, str(tmp_path / "n.pt"), progress=False,
                                  calibration_data=str(more), nuisance_copies=True)  # fmt: skip
    assert copied["val_frames_calibrate"] == 2 * 40
    assert copied["ood_distance"] == pytest.approx(res["ood_distance"])  # the clean frames only
    # a recording unlike DATA (its frames 64 px) or with --compare: one line, nothing written
    other = tmp_path / "other"
    write_synthetic(other, n_sequences=2, frames_per_sequence=8, size_px=64, seed=2)
    bad = str(tmp_path / "bad.pt")
    argv = ["--model", src, "--data", data, "--out", bad, "--calibration-data", str(other)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "--calibration-data" in err and "(64, 64, 3)" in err and "(48, 48, 3)" in err
    assert main([*argv[:-1], str(more), "--compare"]) == 2
    assert "--compare" in capsys.readouterr().err
    assert not os.path.exists(bad)
