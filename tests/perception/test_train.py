"""Training: two real epochs on the synthetic set (loss falls), checkpoint contents and errors."""

import dataclasses
import os

import numpy as np
import pytest
import torch

from perception.errors import CheckpointError, CheckpointMismatch, InvalidConfig, TrainingDiverged
from perception.model.checkpoint import load_checkpoint, save_checkpoint
from perception.model.network import ARCHITECTURE_ID, ForceRegressor, NetworkConfig
from perception.training.train import TrainConfig


def test_two_epochs_loss_falls(trained):
    h = trained.history
    assert len(h) == 2
    assert all(np.isfinite([r.train_loss, r.val_loss]).all() for r in h)
    assert h[1].train_loss < h[0].train_loss
    assert os.path.getsize(trained.curve_png) > 1000
    assert trained.sigma_p95_n > 0


def test_checkpoint_contents(trained, tmp_path):
    ck = load_checkpoint(trained.checkpoint_path, expected_input_size_px=32)
    assert ck.input_size_px == 32
    assert ck.sigma_p95_n == pytest.approx(trained.sigma_p95_n)
    assert ck.training["frames"] == {"train": 32, "val": 16, "test": 16}
    assert ck.training["split"]["kind"] == "sequence"
    assert ck.metrics["test_mae_n"] == pytest.approx(trained.test_mae_n)
    assert not ck.model.training
    payload = torch.load(trained.checkpoint_path, weights_only=True)
    assert payload["architecture"] == ARCHITECTURE_ID
    assert payload["state_dict"]["head.fc1.weight"].dtype == torch.float16  # shipped fp16
    assert payload["normalisation"]["mean"] == [0.485, 0.456, 0.406]
    assert ck.model.config.input_norm == "imagenet"
    del payload["network"]["input_norm"]  # a checkpoint from before the option: ImageNet's
    older = tmp_path / "older.pt"
    torch.save(payload, older)
    assert load_checkpoint(older).model.config.input_norm == "imagenet"


def test_checkpoint_of_another_architecture_or_size(trained, tmp_path):
    with pytest.raises(CheckpointMismatch, match="input_size_px is 32, expected 384"):
        load_checkpoint(trained.checkpoint_path, expected_input_size_px=384)
    payload = torch.load(trained.checkpoint_path, weights_only=True)
    payload["architecture"] = "resnet50/v1"
    other = tmp_path / "other.pt"
    torch.save(payload, other)
    with pytest.raises(CheckpointMismatch, match="architecture is 'resnet50/v1'") as err:
        load_checkpoint(other)
    assert err.value.expected == ARCHITECTURE_ID
    payload = torch.load(trained.checkpoint_path, weights_only=True)
    payload["state_dict"]["head.fc1.weight"] = torch.zeros(512, 1280)
    torch.save(payload, other)
    with pytest.raises(CheckpointMismatch, match="weights"):
        load_checkpoint(other)
    payload["state_dict"]["head.fc1.weight"] = [0.0] * 4  # not a tensor
    torch.save(payload, other)
    with pytest.raises(CheckpointMismatch, match=r"head\.fc1\.weight"):
        load_checkpoint(other)
    torch.save(ForceRegressor().state_dict(), other)  # a bare state dict, not a checkpoint
    with pytest.raises(CheckpointMismatch, match="format"):
        load_checkpoint(other)
    payload = torch.load(trained.checkpoint_path, weights_only=True)
    payload["network"] = {"head_dropout_p": 0.2, "width_multiplier": 1.5}  # another variant
    torch.save(payload, other)
    with pytest.raises(CheckpointMismatch, match="network"):
        load_checkpoint(other)
    payload["network"] = {"head_dropout_p": 1.5}  # out of range
    torch.save(payload, other)
    with pytest.raises(CheckpointMismatch, match="network"):
        load_checkpoint(other)
    payload = torch.load(trained.checkpoint_path, weights_only=True)
    del payload["sigma_p95_n"]
    torch.save(payload, other)
    with pytest.raises(CheckpointError, match="sigma_p95_n"):
        load_checkpoint(other)
    (tmp_path / "junk.pt").write_text("not torch")
    with pytest.raises(CheckpointError, match="not a readable"):
        load_checkpoint(tmp_path / "junk.pt")


@pytest.mark.parametrize("input_norm", ["imagenet", "per_crop"])
def test_fp32_roundtrip_exact(tmp_path, input_norm):
    torch.manual_seed(0)
    m = ForceRegressor(NetworkConfig(input_norm=input_norm)).eval()
    save_checkpoint(tmp_path / "a.pt", m, 64, 0.1, 8, fp16=False)
    ck = load_checkpoint(tmp_path / "a.pt")
    assert ck.model.config.input_norm == input_norm
    x = torch.rand(1, 3, 64, 64)
    with torch.no_grad():
        assert torch.equal(m(x), ck.model(x))


@pytest.mark.parametrize(
    "field,value",
    [
        ("input_size_px", 40),
        ("lr", 0.0),
        ("split", "random"),
        ("batch_size", 1),
        ("min_lr", 1.0),
        ("head_dropout_p", 1.0),
        ("input_norm", "clahe"),
        ("augment_preset", "mild"),
    ],
)
def test_bad_train_config(field, value):
    with pytest.raises(InvalidConfig, match=field):
        dataclasses.replace(TrainConfig(), **{field: value})


def test_optuna_search_sqlite(tiny_dataset, tmp_path):
    optuna = pytest.importorskip("optuna")
    from perception.training.tune import SearchSpace, tune

    base = TrainConfig(input_size_px=32, augment=False, threads=1)
    space = SearchSpace(
        batch_size=(8, 16), lr=(1e-4, 5e-4), early_stop_patience_epochs=(1, 2), epochs=(1, 1)
    )
    out = tmp_path / "best.pt"
    res = tune(tiny_dataset, out, 2, base=base, space=space, progress=False)
    assert res.storage.startswith("sqlite:///") and res.n_trials == 2
    assert os.path.isfile(out) and load_checkpoint(out).input_size_px == 32
    study = optuna.load_study(study_name=res.study_name, storage=res.storage)
    assert len(study.trials) == 2  # persisted in the SQLite file
    assert set(res.best_params) == {"batch_size", "lr", "early_stop_patience_epochs", "epochs"}
    # another machine joins the same study through its RDB URL (not the default beside --out)
    other = tmp_path / "elsewhere" / "best.pt"
    res2 = tune(tiny_dataset, other, 1, storage=res.storage, base=base, space=space, progress=False)
    assert res2.storage == res.storage and res2.n_trials == 3
    assert len(optuna.load_study(study_name=res.study_name, storage=res.storage).trials) == 3
    assert not os.path.exists(tmp_path / "elsewhere" / "best_optuna.db")
    with pytest.raises(InvalidConfig, match="optuna_storage"):
        tune(tiny_dataset, out, 1, storage="nosuchdb://x", base=base, space=space, progress=False)


def test_training_leaves_denormals_enabled(trained):
    # train() flushes denormals while it runs; the process-wide state must be restored
    assert float(torch.tensor([1e-39]) * 1.0) != 0.0


def test_frame_split_option_trains_and_evaluates(tiny_dataset, tmp_path, capsys):
    import json

    from perception.data.dataset import load_dataset
    from perception.data.splits import split_by_frame
    from perception.evaluation.evaluate import EvaluateConfig, evaluate
    from teleop.cli import main as silsim

    rc = silsim(
        [
            "train",
            "--data",
            str(tiny_dataset),
            "--out",
            str(tmp_path / "frame.pt"),
            "--size",
            "32",
            "--epochs",
            "1",
            "--batch-size",
            "8",
            "--no-augment",
            "--threads",
            "1",
            "--split",
            "frame",
            "--precise-bn-batches",  # a one-epoch net's recomputed BN statistics are tiny, and
            "0",  # it then amplifies the estimator's channels-last rounding beyond 1e-3 N
            "--json",
            "--quiet",
        ]
    )
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)  # one JSON object, nothing else on stdout
    assert summary["epochs_run"] == 1 and os.path.isfile(summary["curve_png"])
    ck = load_checkpoint(summary["checkpoint"])
    assert ck.training["split"]["kind"] == "frame"
    assert ck.training["frames"] == {"train": 38, "val": 13, "test": 13}
    # the leakage this option exists to measure: every test frame's sequence is also trained on
    ds = load_dataset(tiny_dataset)
    trained_seqs = {ds.records[i].sequence_id for i in split_by_frame(ds.records, 0).train}
    assert set(ck.training["split"]["test_sequences"]) <= trained_seqs
    rep = evaluate(
        tiny_dataset,
        summary["checkpoint"],
        tmp_path / "eval",
        EvaluateConfig(backend="torch", baselines=False, progress=False, threads=1),
    )
    assert rep.metrics["split"]["kind"] == "frame" and rep.metrics["n_frames"] == 13
    # the same frames as training's test part (only the fp16 weight rounding differs)
    assert rep.metrics["cnn"]["regression"]["mae"] == pytest.approx(summary["test_mae_n"], abs=1e-3)
    assert silsim(["train", "--data", str(tmp_path / "none"), "--out", "x.pt"]) == 2


def test_nan_validation_loss_is_a_clear_error(tiny_dataset, tmp_path, monkeypatch):
    import perception.training.train as T

    real = T._run_epoch

    def nan_val(model, loader, opt, progress, desc):
        loss, mae = real(model, loader, opt, progress, desc)
        return (loss, mae) if opt is not None else (float("nan"), float("nan"))

    monkeypatch.setattr(T, "_run_epoch", nan_val)
    cfg = TrainConfig(input_size_px=32, epochs=2, batch_size=8, augment=False, threads=1)
    with pytest.raises(TrainingDiverged, match="never finite") as err:
        T.train(tiny_dataset, tmp_path / "nan.pt", cfg, progress=False)
    assert len(err.value.val_losses) == 2
    assert not os.path.exists(tmp_path / "nan.pt")


def test_early_stopping_restores_best_and_plateau_halves_lr(tiny_dataset, tmp_path, monkeypatch):
    import copy

    import perception.training.train as T

    real, scripted, states = T._run_epoch, iter([1.0, 0.5, 0.6, 0.7, 0.8, 0.9]), []

    def fake_val(model, loader, opt, progress, desc):
        if opt is not None:
            return real(model, loader, opt, progress, desc)
        states.append(copy.deepcopy(model.state_dict()))
        loss = next(scripted)
        return loss, loss

    monkeypatch.setattr(T, "_run_epoch", fake_val)
    cfg = TrainConfig(
        input_size_px=32,
        epochs=6,
        batch_size=8,
        augment=False,
        threads=1,
        precise_bn_batches=0,  # the restored state must be epoch 2's, BN statistics included
        early_stop_patience_epochs=3,
        plateau_patience_epochs=1,
        fp16_weights=False,
    )
    res = T.train(tiny_dataset, tmp_path / "es.pt", cfg, progress=False)
    assert len(res.history) == 5 and res.stopped_early  # 3 epochs without improving on 0.5
    assert res.best_epoch == 2 and res.best_val_loss == 0.5
    lrs = [r.lr for r in res.history]  # 2 flat epochs (> patience 1) halve it for epoch 5
    assert lrs[:4] == [cfg.lr] * 4 and lrs[4] == pytest.approx(cfg.lr * 0.5)
    restored = load_checkpoint(res.checkpoint_path).model.state_dict()
    assert all(torch.equal(restored[k], v) for k, v in states[1].items())  # epoch 2's weights
    assert not all(torch.equal(restored[k], v) for k, v in states[4].items())


def test_resumed_one_plus_one_epochs_equal_two_epochs(tiny_dataset, tmp_path):
    """Bit for bit on one thread: optimizer, scheduler, best weights and every RNG restored."""
    import perception.training.train as T
    from perception.training.resume import state_path

    cfg = TrainConfig(
        input_size_px=32, epochs=2, batch_size=8, seed=3, threads=1, fp16_weights=False
    )  # augmentation on: its generator must be restored too
    whole = T.train(tiny_dataset, tmp_path / "whole.pt", cfg, progress=False)
    one = dataclasses.replace(cfg, epochs=1)
    T.train(tiny_dataset, tmp_path / "split.pt", one, progress=False)
    assert os.path.isfile(state_path(tmp_path / "split.pt"))
    resumed = T.train(tiny_dataset, tmp_path / "split.pt", cfg, progress=False, resume=True)
    assert len(resumed.history) == 2 and resumed.best_epoch == whole.best_epoch
    for a, b in zip(whole.history, resumed.history, strict=True):
        assert a[:6] == b[:6]  # losses, MAEs and lr equal; only wall times differ
    wa = load_checkpoint(whole.checkpoint_path).model.state_dict()
    wb = load_checkpoint(resumed.checkpoint_path).model.state_dict()
    assert all(torch.equal(wa[k], wb[k]) for k in wa)
    assert resumed.sigma_p95_n == whole.sigma_p95_n


def test_precise_batchnorm_sets_the_population_statistics_and_nothing_else(tiny_dataset):
    """The stem's BN mean becomes the average of its conv's outputs over the (unaugmented)
    training crops; weights, momenta and eval mode are left as they were."""
    import perception.training.train as T
    from perception.data.dataset import load_dataset
    from perception.data.torch_data import FrameTensorDataset

    ds = load_dataset(tiny_dataset)
    idx = list(range(len(ds.records)))
    cfg = TrainConfig(input_size_px=32, precise_bn_batches=1000)
    model = ForceRegressor()
    conv, bn = model.backbone.stem[0], model.backbone.stem[1]
    bn.running_mean.fill_(100.0)
    stats = ("running_mean", "running_var", "num_batches_tracked")
    before = {k: v.clone() for k, v in model.state_dict().items() if not k.endswith(stats)}
    T._precise_batchnorm(model, T._precise_bn_set(ds, idx, cfg))
    x = torch.stack([FrameTensorDataset(ds, idx, 32)[i][0] for i in range(len(idx))])
    with torch.no_grad():
        expected = conv((x - model.input_mean) / model.input_std).mean(dim=(0, 2, 3))
    torch.testing.assert_close(bn.running_mean, expected, rtol=1e-4, atol=1e-5)
    after = model.state_dict()
    assert all(torch.equal(before[k], after[k]) for k in before)
    assert bn.momentum == 0.1 and not model.training
    with pytest.raises(InvalidConfig, match="precise_bn_batches"):
        TrainConfig(precise_bn_batches=-1)


def test_the_checkpoint_carries_the_precise_statistics_of_its_weights(tiny_dataset, tmp_path):
    """The best weights were copied after their validation's precise BN: recomputing it on
    the checkpoint changes nothing (no second pass at the end is needed)."""
    import perception.training.train as T
    from perception.data.dataset import load_dataset
    from perception.data.splits import make_split

    cfg = TrainConfig(input_size_px=32, epochs=2, batch_size=8, augment=False, threads=1,
                      fp16_weights=False, precise_bn_batches=2)  # fmt: skip
    model = load_checkpoint(T.train(tiny_dataset, tmp_path / "m.pt", cfg, progress=False)
                            .checkpoint_path).model  # fmt: skip
    saved = {k: v.clone() for k, v in model.state_dict().items()}
    ds = load_dataset(tiny_dataset)
    T._precise_batchnorm(model, T._precise_bn_set(ds, list(make_split(ds.records).train), cfg))
    for k, v in model.state_dict().items():
        torch.testing.assert_close(v, saved[k], rtol=1e-5, atol=1e-5)  # layout rounding


def test_resume_revalidates_the_saved_best_with_precise_bn(tiny_dataset, tmp_path):
    import perception.training.train as T

    cfg = TrainConfig(input_size_px=32, epochs=1, batch_size=8, augment=False, threads=1,
                      precise_bn_batches=0)  # fmt: skip
    first = T.train(tiny_dataset, tmp_path / "m.pt", cfg, progress=False)
    on = dataclasses.replace(cfg, precise_bn_batches=2)
    again = T.train(tiny_dataset, tmp_path / "m.pt", on, progress=False, resume=True)
    assert again.best_epoch == 1 and again.history == first.history
    assert again.best_val_loss != first.best_val_loss  # measured with the population statistics


def test_resume_can_step_the_learning_rate_down(tiny_dataset, tmp_path):
    import perception.training.train as T

    cfg = TrainConfig(input_size_px=32, epochs=1, batch_size=8, augment=False, threads=1)
    with pytest.raises(InvalidConfig, match="set_lr"):
        T.train(tiny_dataset, tmp_path / "m.pt", cfg, progress=False, set_lr=1e-4)
    T.train(tiny_dataset, tmp_path / "m.pt", cfg, progress=False)
    two = dataclasses.replace(cfg, epochs=2)
    r = T.train(tiny_dataset, tmp_path / "m.pt", two, progress=False, resume=True, set_lr=1e-4)
    assert [h.lr for h in r.history] == [cfg.lr, 1e-4]
    three = dataclasses.replace(cfg, epochs=3)  # a later resume keeps the stepped rate
    r = T.train(tiny_dataset, tmp_path / "m.pt", three, progress=False, resume=True)
    assert r.history[2].lr == 1e-4


def test_resume_refuses_other_options_or_a_missing_state(tiny_dataset, tmp_path):
    import perception.training.train as T
    from perception.errors import ResumeMismatch

    cfg = TrainConfig(input_size_px=32, epochs=1, batch_size=8, augment=False, threads=1)
    with pytest.raises(CheckpointError, match="no training state"):
        T.train(tiny_dataset, tmp_path / "m.pt", cfg, progress=False, resume=True)
    T.train(tiny_dataset, tmp_path / "m.pt", cfg, progress=False)
    other = dataclasses.replace(cfg, lr=1e-4, epochs=2)
    with pytest.raises(ResumeMismatch, match=r"lr: saved 0\.0005, now 0\.0001") as err:
        T.train(tiny_dataset, tmp_path / "m.pt", other, progress=False, resume=True)
    assert set(err.value.differences) == {"lr"}


def test_fine_tuning_starts_from_the_checkpoint_and_records_it(trained, tiny_dataset, tmp_path):
    """--init-from: the first epoch starts at the checkpoint's weights (its validation loss
    with no step taken equals the checkpoint's), the card can name where they came from, and
    appearance randomisation trains; a checkpoint of another input size is refused."""
    import perception.training.train as T

    cfg = TrainConfig(input_size_px=32, epochs=1, batch_size=8, augment=False, threads=1,
                      precise_bn_batches=0, lr=1e-9, min_lr=1e-9,
                      init_checkpoint=str(trained.checkpoint_path))  # fmt: skip
    tuned = T.train(tiny_dataset, tmp_path / "ft.pt", cfg, progress=False)
    base = load_checkpoint(trained.checkpoint_path).model.state_dict()
    after = load_checkpoint(tuned.checkpoint_path).model.state_dict()
    moved = max(
        float((after[k].float() - base[k].float()).abs().max())
        for k in base
        if not k.endswith(("running_mean", "running_var", "num_batches_tracked"))
    )
    assert moved < 1e-3  # lr 1e-9: the weights are the checkpoint's (fp16 rounding aside)
    assert tuned.test_mae_n == pytest.approx(trained.test_mae_n, abs=0.05)
    src = load_checkpoint(tuned.checkpoint_path).training["initialised_from"]
    assert src["checkpoint"] == os.path.basename(trained.checkpoint_path)
    assert len(src["history"]) == 2 and src["best_epoch"] == trained.best_epoch
    looks = dataclasses.replace(cfg, lr=1e-3, min_lr=1e-6, appearance_p=1.0, epochs=2,
                                input_norm="per_crop", appearance_weights=(3, 1, 1, 1))  # fmt: skip
    r = T.train(tiny_dataset, tmp_path / "look.pt", looks, progress=False)
    assert all(np.isfinite(h.train_loss) for h in r.history)
    look = load_checkpoint(r.checkpoint_path)
    assert look.model.config.input_norm == "per_crop"
    assert look.training["config"]["appearance_weights"] == [3, 1, 1, 1]
    with pytest.raises(CheckpointMismatch, match="input_size_px is 32, expected 64"):
        T.train(tiny_dataset, tmp_path / "x.pt", dataclasses.replace(cfg, input_size_px=64),
                progress=False)  # fmt: skip
    with pytest.raises(InvalidConfig, match="appearance_p"):
        TrainConfig(appearance_p=2.0)
    with pytest.raises(InvalidConfig, match="kind_weights"):
        TrainConfig(appearance_p=0.5, appearance_weights=(1, 1))
    with pytest.raises(InvalidConfig, match=r"appearance_weights.*appearance_p > 0"):
        TrainConfig(appearance_weights=(3, 1, 1, 1))  # weights with nothing to weigh: refused


def test_appearance_weights_option_parses_and_refuses_a_bad_list_in_one_line(capsys):
    import argparse

    from perception.training.cli import add_arguments
    from teleop.cli import main as silsim

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    args = parser.parse_args(["--data", "d", "--out", "o.pt", "--appearance-weights", "3,1,1,1"])
    assert args.appearance_weights == (3.0, 1.0, 1.0, 1.0)
    assert parser.parse_args(["--data", "d", "--out", "o.pt"]).appearance_weights is None
    with pytest.raises(SystemExit) as exit_:
        silsim(["train", "--data", "d", "--out", "o.pt", "--appearance-weights", "3,x,1"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "haze, stains, highlights, cutouts" in err and "Traceback" not in err


def test_resume_reads_a_field_added_since_the_state_was_saved_as_its_default(
    tiny_dataset, tmp_path
):
    import perception.training.train as T
    from perception.training.resume import state_path

    cfg = TrainConfig(input_size_px=32, epochs=1, batch_size=8, augment=False, threads=1,
                      precise_bn_batches=0)  # fmt: skip
    T.train(tiny_dataset, tmp_path / "m.pt", cfg, progress=False)
    state = torch.load(state_path(tmp_path / "m.pt"), weights_only=True)
    for added in ("appearance_p", "init_checkpoint", "input_norm", "augment_preset",
                  "appearance_weights", "oversample_from_n", "oversample_factor"):  # fmt: skip
        del state["config"][added]  # a state saved before these fields existed
    torch.save(state, state_path(tmp_path / "m.pt"))
    two = dataclasses.replace(cfg, epochs=2)
    assert len(T.train(tiny_dataset, tmp_path / "m.pt", two, progress=False, resume=True)
               .history) == 2  # fmt: skip


def test_precise_bn_sees_the_appearance_nuisances_training_had_the_same_each_pass(tiny_dataset):
    import perception.training.train as T
    from perception.data.dataset import load_dataset

    ds = load_dataset(tiny_dataset)
    idx = list(range(len(ds.records)))
    model = ForceRegressor()
    bn = model.backbone.stem[1]
    looks = T._precise_bn_set(ds, idx, TrainConfig(input_size_px=32, appearance_p=1.0))
    T._precise_batchnorm(model, looks)
    first = bn.running_var.clone()
    T._precise_batchnorm(model, looks)
    assert torch.equal(bn.running_var, first)  # seeded: one set of nuisances, every pass
    clean = T._precise_bn_set(ds, idx, TrainConfig(input_size_px=32))
    assert clean.appearance_config is None and looks.appearance_config is not None
    T._precise_batchnorm(model, clean)
    assert not torch.allclose(bn.running_var, first)


def test_the_held_out_mae_is_scored_as_the_runtime_reads_it_clipped(tiny_dataset, tmp_path,
                                                                     monkeypatch):  # fmt: skip
    """A network that reads -1 N everywhere: the guardrails show 0 N, so its held-out MAE
    is the mean true force, not the mean true force + 1 (as the raw output would score)."""
    import perception.training.train as T

    real = T.predict_embeddings

    def reads_minus_one(model, ds):
        emb, pred = real(model, ds)
        return emb, np.full_like(pred, -1.0)

    monkeypatch.setattr(T, "predict_embeddings", reads_minus_one)
    cfg = TrainConfig(input_size_px=32, epochs=1, batch_size=8, augment=False, threads=1,
                      precise_bn_batches=0)  # fmt: skip
    r = T.train(tiny_dataset, tmp_path / "m.pt", cfg, progress=False)
    from perception.data.dataset import load_dataset
    from perception.data.splits import make_split

    ds = load_dataset(tiny_dataset)
    y = np.array([ds.records[i].force_n for i in make_split(ds.records, "sequence", 0).test])
    assert y.mean() > 0.5  # the raw output would score y.mean() + 1
    assert r.test_mae_n == pytest.approx(y.mean(), abs=1e-5)


def test_oversampling_draws_the_loaded_frames_k_times_as_often(tiny_dataset):
    """Per frame, those at or above the force are drawn ~K times as often; an epoch keeps its
    length; without oversampling the loader is the plain shuffle it was."""
    import perception.training.train as T
    from perception.data.dataset import load_dataset
    from perception.data.torch_data import FrameTensorDataset

    dataset = load_dataset(tiny_dataset)
    ds = FrameTensorDataset(dataset, list(range(len(dataset.records))), 32)
    forces = ds.forces_n()
    from_n = float(np.median(forces))
    loaded = forces >= from_n
    assert 0 < loaded.sum() < len(ds)
    cfg = TrainConfig(oversample_from_n=from_n, oversample_factor=3.0)
    draws = np.zeros(len(ds))
    loader = T._loader(ds, 8, True, 0, cfg)
    for _ in range(300):
        idx = list(loader.sampler)
        assert len(idx) == len(ds)
        np.add.at(draws, idx, 1)
    ratio = draws[loaded].mean() / draws[~loaded].mean()
    assert 2.7 < ratio < 3.3
    plain = T._loader(ds, 8, True, 0, TrainConfig())
    assert isinstance(plain.sampler, torch.utils.data.RandomSampler)
    assert sorted(plain.sampler) == list(range(len(ds)))  # each frame once an epoch


def test_oversampled_training_resumes_bit_for_bit_and_is_recorded(tiny_dataset, tmp_path):
    import perception.training.train as T

    cfg = TrainConfig(input_size_px=32, epochs=2, batch_size=8, seed=3, threads=1,
                      fp16_weights=False, precise_bn_batches=0, oversample_from_n=0.5,
                      oversample_factor=4.0)  # fmt: skip
    whole = T.train(tiny_dataset, tmp_path / "whole.pt", cfg, progress=False)
    T.train(tiny_dataset, tmp_path / "split.pt", dataclasses.replace(cfg, epochs=1), progress=False)
    resumed = T.train(tiny_dataset, tmp_path / "split.pt", cfg, progress=False, resume=True)
    for a, b in zip(whole.history, resumed.history, strict=True):
        assert a[:6] == b[:6]
    plain = T.train(tiny_dataset, tmp_path / "plain.pt", dataclasses.replace(
        cfg, oversample_from_n=0.0, oversample_factor=1.0), progress=False)  # fmt: skip
    assert plain.history[0][1] != whole.history[0][1]  # other frames drawn, another loss
    saved = load_checkpoint(whole.checkpoint_path).training["config"]
    assert (saved["oversample_from_n"], saved["oversample_factor"]) == (0.5, 4.0)


@pytest.mark.parametrize(
    ("from_n", "factor", "match"),
    [
        (4.0, 0.5, "a factor >= 1"),
        (6.0, 2.0, r"a force in \[0, 5\] N"),
        (4.0, 1.0, "both set"),  # a force with nothing to multiply: refused
        (0.0, 3.0, "both set"),
    ],
)
def test_bad_oversampling_is_refused(from_n, factor, match):
    with pytest.raises(InvalidConfig, match=match):
        TrainConfig(oversample_from_n=from_n, oversample_factor=factor)


def test_oversampling_options_parse():
    import argparse

    from perception.training.cli import add_arguments

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    args = parser.parse_args(["--data", "d", "--out", "o.pt", "--oversample-from-n", "4",
                              "--oversample-factor", "3"])  # fmt: skip
    assert (args.oversample_from_n, args.oversample_factor) == (4.0, 3.0)
    args = parser.parse_args(["--data", "d", "--out", "o.pt"])
    assert (args.oversample_from_n, args.oversample_factor) == (0.0, 1.0)
