"""Training of the force regressor (the paper's section 2.3, from scratch).

MSE loss, MAE metric, Adam, early stopping on the validation loss (patience 10, best weights
restored), ReduceLROnPlateau (x0.5 after 5 flat epochs, floor 1e-6), the paper's augmentations
on the training part only, tqdm progress on stderr, a training-curve PNG.

Learning rate: the paper fine-tunes ImageNet weights at 1e-5. No pretrained weights exist here
(no download), so the default trains from scratch at 5e-4, the top of the paper's own Optuna
range (5e-6..5e-4): a randomly initialised network needs the high end, and 1e-3 made the
training loss rise over the first epochs on the synthetic test set (measured). The plateau
schedule halves it down to 1e-6 as validation flattens. The output bias starts at the mean
training force, so the first steps learn image features, not the label offset.
"""

from __future__ import annotations

import copy
import math
import os
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import NamedTuple

import numpy as np
import torch
from torch.utils.data import DataLoader, WeightedRandomSampler

from haptics.bands import FORCE_RANGE_MAX_N
from perception.data.appearance import AppearanceConfig
from perception.data.augment import AUGMENT_PRESETS
from perception.data.dataset import load_dataset
from perception.data.splits import SPLIT_KINDS, make_split, validation_halves
from perception.data.torch_data import FrameTensorDataset, select_estimable
from perception.errors import InvalidConfig, TrainingDiverged, check_seed
from perception.model.checkpoint import check_checkpoint_path, save_checkpoint
from perception.model.network import (
    ForceRegressor,
    NetworkConfig,
    load_pretrained_backbone,
    with_flow_channel,
)
from perception.runtime.roi import RoiConfig
from perception.runtime.uncertainty import head_weights, mc_head
from perception.training.resume import load_train_state, save_train_state, state_path

__all__ = ["EpochRecord", "TrainConfig", "TrainResult", "predict_embeddings", "train"]


@dataclass(frozen=True)
class TrainConfig:
    """Training hyper-parameters (defaults: the paper's callbacks, lr for training from scratch)."""

    input_size_px: int = 128
    epochs: int = 100
    batch_size: int = 16
    lr: float = 5e-4
    early_stop_patience_epochs: int = 10
    plateau_factor: float = 0.5
    plateau_patience_epochs: int = 5
    min_lr: float = 1e-6
    seed: int = 0
    split: str = "sequence"
    augment: bool = True
    head_dropout_p: float = 0.2
    drop_connect_rate: float = 0.2
    mc_samples: int = 8
    threads: int = 0  # 0: every core
    fp16_weights: bool = True
    pretrained_backbone: str = ""  # local state-dict file, "" for none
    max_train_s: float = 0.0  # wall-clock budget [s], 0 for none
    roi_half_width_m: float = 0.0  # tip-centred ROI (perception.runtime.roi) [m]; 0: full frames
    calibrate: bool = False  # early-stop on half the val sequences, calibrate on the other
    calibration_level: float = 0.9
    precise_bn_batches: int = 300  # BN statistics before validation (_precise_batchnorm); 0: off
    appearance_p: float = 0.0  # share of training crops given a nuisance (data.appearance)
    appearance_weights: tuple[float, ...] | None = None  # per APPEARANCE_KINDS; None: uniform
    init_checkpoint: str = ""  # a checkpoint whose weights start the run (fine-tuning)
    input_norm: str = "imagenet"  # how the network normalises its input (INPUT_NORMS)
    augment_preset: str = "paper"  # the augmentation ranges (data.augment.AUGMENT_PRESETS)
    oversample_from_n: float = 0.0  # training frames at or above this force [N] are drawn
    oversample_factor: float = 1.0  # this many times as often as the others (1: plain shuffle)
    flow_channel: bool = False  # OF-2: flow magnitude as a 4th input channel (a comparator)

    def __post_init__(self) -> None:
        ints = {
            "input_size_px": 16,
            "epochs": 1,
            "batch_size": 2,
            "mc_samples": 2,
            "early_stop_patience_epochs": 1,
            "plateau_patience_epochs": 1,
        }
        for name, lo in ints.items():
            if int(getattr(self, name)) < lo:
                raise InvalidConfig(name, getattr(self, name), f"an integer >= {lo}")
        if self.input_size_px % 32:
            raise InvalidConfig("input_size_px", self.input_size_px, "a multiple of 32")
        if not 0 < self.lr < 1:
            raise InvalidConfig("lr", self.lr, "in (0, 1)")
        if not 0 < self.min_lr <= self.lr:
            raise InvalidConfig("min_lr", self.min_lr, f"in (0, lr={self.lr}]")
        if not 0 < self.plateau_factor < 1:
            raise InvalidConfig("plateau_factor", self.plateau_factor, "in (0, 1)")
        if self.split not in SPLIT_KINDS:
            raise InvalidConfig("split", self.split, f"one of {', '.join(SPLIT_KINDS)}")
        if self.threads < 0 or self.max_train_s < 0 or self.precise_bn_batches < 0:
            raise InvalidConfig(
                "threads/max_train_s/precise_bn_batches",
                (self.threads, self.max_train_s, self.precise_bn_batches),
                ">= 0",
            )
        if not math.isfinite(self.max_train_s):  # NaN passed the >= 0 check and never stopped
            raise InvalidConfig("max_train_s", self.max_train_s, "a finite number of seconds")
        check_seed(self.seed)
        if self.roi_half_width_m:
            RoiConfig(self.roi_half_width_m)
        if self.augment_preset not in AUGMENT_PRESETS:
            raise InvalidConfig(
                "augment_preset", self.augment_preset, f"one of {', '.join(AUGMENT_PRESETS)}"
            )
        if not 0 <= self.appearance_p <= 1:
            raise InvalidConfig("appearance_p", self.appearance_p, "a share in [0, 1]")
        if self.init_checkpoint and self.pretrained_backbone:
            raise InvalidConfig(
                "init_checkpoint", self.init_checkpoint, "'' when pretrained_backbone is given"
            )
        if self.flow_channel and self.pretrained_backbone:
            raise InvalidConfig(
                "pretrained_backbone", self.pretrained_backbone, "'' with flow_channel (RGB only)"
            )
        _ = self.network_config  # raises InvalidConfig for a bad rate or input_norm
        if not (self.oversample_factor >= 1 and 0 <= self.oversample_from_n <= FORCE_RANGE_MAX_N):
            raise InvalidConfig(
                "oversample_factor/oversample_from_n",
                (self.oversample_factor, self.oversample_from_n),
                f"a factor >= 1 and a force in [0, {FORCE_RANGE_MAX_N:g}] N",
            )
        if (self.oversample_factor > 1) != (self.oversample_from_n > 0):
            raise InvalidConfig(
                "oversample_factor/oversample_from_n",
                (self.oversample_factor, self.oversample_from_n),
                "both set (a factor > 1 and a force > 0) or neither",
            )
        if self.appearance_weights is not None:
            if not self.appearance_p:
                raise InvalidConfig(
                    "appearance_weights", self.appearance_weights, "only with appearance_p > 0"
                )
            AppearanceConfig(kind_weights=self.appearance_weights)  # raises for bad weights

    @property
    def network_config(self) -> NetworkConfig:
        """The network this training builds."""
        return NetworkConfig(
            self.drop_connect_rate, self.head_dropout_p, self.input_norm, self.flow_channel
        )

    @property
    def appearance(self) -> AppearanceConfig | None:
        """The appearance randomisation training crops get, or None when it is off."""
        if not self.appearance_p:
            return None
        return AppearanceConfig(probability=self.appearance_p, kind_weights=self.appearance_weights)

    @property
    def thread_count(self) -> int:
        """The torch threads training runs on (`threads`, 0 meaning every core)."""
        return self.threads or os.cpu_count() or 1


class EpochRecord(NamedTuple):
    """One epoch: losses [N^2], MAEs [N], learning rate, wall time [s]."""

    epoch: int
    train_loss: float
    train_mae_n: float
    val_loss: float
    val_mae_n: float
    lr: float
    time_s: float


class TrainResult(NamedTuple):
    """What a training run produced."""

    checkpoint_path: str
    curve_png: str
    history: tuple[EpochRecord, ...]
    best_epoch: int
    best_val_loss: float
    sigma_p95_n: float
    test_mae_n: float
    test_rmse_n: float
    train_time_s: float
    stopped_early: bool


def _step_lr(opt, sched, lr: float, progress: bool) -> None:
    """Continue at `lr`; the plateau count starts afresh so the new rate gets its patience."""
    old = opt.param_groups[0]["lr"]
    for group in opt.param_groups:
        group["lr"] = lr
    sched.num_bad_epochs = 0
    if progress:
        print(f"learning rate {old:.2e} -> {lr:.2e}", file=sys.stderr)


_PRECISE_BN_BATCH = 32


def _precise_bn_set(dataset, train_idx, cfg: TrainConfig) -> FrameTensorDataset | None:
    """The training crops precise BN averages over (a seeded subset), or None when it is off:
    without the geometric augmentation, with the appearance nuisances when training has them
    (the same seeded draws every pass). Measured on the robot-view fine-tuning (appearance
    share 0.5, epoch 2): statistics of clean crops gave clean test crops an MAE of 0.114 N,
    statistics of the crops as trained 0.095 N (and blood 0.30 -> 0.21 N, glare 0.37 -> 0.26 N):
    the batches training normalised by held nuisances."""
    if not cfg.precise_bn_batches:
        return None
    n = min(len(train_idx), cfg.precise_bn_batches * _PRECISE_BN_BATCH)
    # in random order: batches of neighbouring frames (one sequence) would make every batch's
    # variance, and so their average, miss the spread between sequences
    pick = np.random.default_rng(cfg.seed).permutation(len(train_idx))[:n].tolist()
    return FrameTensorDataset(
        dataset, [train_idx[k] for k in pick], cfg.input_size_px, seed=cfg.seed + 1,
        roi_half_width_m=cfg.roi_half_width_m, appearance_config=cfg.appearance,
        flow_channel=cfg.flow_channel,
    )  # fmt: skip


def _precise_batchnorm(model, crops: FrameTensorDataset) -> None:
    """Replace every BatchNorm's running statistics with their plain average over `crops`
    (precise BN; Wu & Johnson, 2021), before each validation (so the best weights keep them;
    a resume re-validates the saved best with them). The
    statistics training leaves are an EMA (momentum 0.1) of the last ~10 batches of augmented
    crops: measured on the robot-view run (epoch 19's weights), the recomputed ones took the
    validation MAE from 0.118 to 0.091 N and the held-out MAE from 0.118 to 0.108 N. No
    gradient step sees them (train-mode BN normalises by the batch). Stochastic depth and
    dropout stay off while they are collected."""
    norms = [m for m in model.modules() if isinstance(m, torch.nn.BatchNorm2d)]
    momenta = [bn.momentum for bn in norms]
    crops.rng = np.random.default_rng(crops.seed)  # the same nuisances every pass
    model.eval()
    for bn in norms:
        bn.reset_running_stats()
        bn.momentum = None  # cumulative average
        bn.train()
    with torch.no_grad():
        for x, _ in _loader(crops, _PRECISE_BN_BATCH, False, 0):
            if len(x) > 1:  # train-mode BatchNorm refuses a batch of one
                model.embed(x.contiguous(memory_format=torch.channels_last))
    for bn, momentum in zip(norms, momenta, strict=True):
        bn.momentum = momentum
    model.eval()


def _rescored_best(model, best_state, bn_set, val_loader, progress: bool) -> tuple[float, dict]:
    """The best weights' validation loss with precise BN, and those weights with its
    statistics; `model` keeps its own state."""
    current = copy.deepcopy(model.state_dict())
    model.load_state_dict(best_state)
    _precise_batchnorm(model, bn_set)
    loss, _ = _run_epoch(model, val_loader, None, progress, "best epoch's val, precise BN")
    rescored = copy.deepcopy(model.state_dict())
    model.load_state_dict(current)
    if progress:
        print(f"best epoch's val loss with precise BN: {loss:.4f}", file=sys.stderr)
    return loss, rescored


def _init_from_checkpoint(model: ForceRegressor, cfg: TrainConfig) -> dict:
    """Load a checkpoint's weights into `model` (fine-tuning); what the card says of them."""
    from perception.model.checkpoint import load_checkpoint

    ck = load_checkpoint(cfg.init_checkpoint, expected_input_size_px=cfg.input_size_px)
    if not math.isclose(ck.roi_half_width_m, cfg.roi_half_width_m, abs_tol=1e-9):
        raise InvalidConfig(
            "roi_half_width_m",
            cfg.roi_half_width_m,
            f"{ck.roi_half_width_m} (the ROI of {cfg.init_checkpoint})",
        )
    if ck.model.config.flow_channel and not cfg.flow_channel:
        raise InvalidConfig(
            "flow_channel", False, f"True (--flow-channel): {cfg.init_checkpoint} is an OF-2 model"
        )
    state = ck.model.state_dict()
    if cfg.flow_channel and not ck.model.config.flow_channel:
        state = with_flow_channel(state)  # OF-2 from an RGB checkpoint: starts as it
    model.load_state_dict(state)
    tr = ck.training
    return {
        "checkpoint": os.path.basename(cfg.init_checkpoint),
        "config": tr.get("config", {}),
        "history": tr.get("history", []),
        "best_epoch": tr.get("best_epoch"),
        "train_time_s": tr.get("train_time_s"),
        "initialised_from": tr.get("initialised_from"),
    }


def _loader(
    ds: FrameTensorDataset, batch: int, shuffle: bool, seed: int, cfg: TrainConfig | None = None
) -> DataLoader:
    """Batches of `ds`, shuffled or in order; with `cfg` oversampling (training), frames at
    or above `cfg.oversample_from_n` are drawn `cfg.oversample_factor` times as often, with
    replacement, an epoch still `len(ds)` frames."""
    g = torch.Generator().manual_seed(seed)
    # A final batch of one breaks BatchNorm in train mode: drop it when training.
    drop_last = shuffle and len(ds) % batch == 1
    if cfg is None or cfg.oversample_factor == 1:
        return DataLoader(ds, batch_size=batch, shuffle=shuffle, generator=g, drop_last=drop_last)
    weights = np.where(ds.forces_n() >= cfg.oversample_from_n, cfg.oversample_factor, 1.0)
    sampler = WeightedRandomSampler(weights.tolist(), len(ds), replacement=True, generator=g)
    return DataLoader(ds, batch_size=batch, sampler=sampler, generator=g, drop_last=drop_last)


def _rng_state(train_loader: DataLoader, train_ds: FrameTensorDataset) -> dict:
    return {
        "torch": torch.get_rng_state(),
        "loader": train_loader.generator.get_state(),
        "augment": train_ds.rng.bit_generator.state,
    }


def _set_rng_state(state: dict, train_loader: DataLoader, train_ds: FrameTensorDataset) -> None:
    torch.set_rng_state(state["torch"])
    train_loader.generator.set_state(state["loader"])
    train_ds.rng.bit_generator.state = state["augment"]


@torch.no_grad()
def predict_embeddings(
    model: ForceRegressor, ds: FrameTensorDataset, batch: int = 64
) -> tuple[np.ndarray, np.ndarray]:
    """Eval-mode embeddings (N, 1280) and dropout-free forces (N,) [N] of a dataset."""
    model.eval()
    embs, preds = [], []
    for x, _ in _loader(ds, batch, False, 0):
        e = model.embed(x.contiguous(memory_format=torch.channels_last))
        embs.append(e.numpy())
        preds.append(model.head(e).numpy())
    if not embs:
        return np.zeros((0, 1280), np.float32), np.zeros(0)
    return np.concatenate(embs), np.concatenate(preds).astype(np.float64)


def _run_epoch(model, loader, opt, progress: bool, desc: str) -> tuple[float, float]:
    from tqdm import tqdm

    model.train(opt is not None)
    total_sq = total_abs = 0.0
    n = 0
    ctx = torch.enable_grad() if opt is not None else torch.no_grad()
    with ctx:
        for x, y in tqdm(loader, desc=desc, file=sys.stderr, disable=not progress, leave=False):
            pred = model(x.contiguous(memory_format=torch.channels_last))
            loss = torch.nn.functional.mse_loss(pred, y)
            if opt is not None:
                opt.zero_grad(set_to_none=True)
                loss.backward()
                opt.step()
            err = (pred.detach() - y).double()
            total_sq += float((err**2).sum())
            total_abs += float(err.abs().sum())
            n += len(y)
    return total_sq / max(n, 1), total_abs / max(n, 1)


def _calibrate(model, dataset, train_idx, val_ds, cal_idx, val_emb, cfg: TrainConfig) -> dict:
    """Fit the calibrated uncertainty (perception.runtime.calibrated): cue model on the
    selection half of val, conformal factor and gate on the calibration half."""
    from perception.evaluation.calibrate import components_sample, fit_calibration

    kw = {"roi_half_width_m": cfg.roi_half_width_m, "flow_channel": cfg.flow_channel}
    tr = FrameTensorDataset(
        dataset, components_sample(train_idx, cfg.seed), cfg.input_size_px, **kw
    )
    cal = FrameTensorDataset(dataset, cal_idx, cfg.input_size_px, **kw)
    weights = head_weights(model)

    def cues(emb, ds):
        res = mc_head(emb, weights, cfg.mc_samples, np.random.default_rng(cfg.seed))
        force = res.force_n.clip(0.0, FORCE_RANGE_MAX_N)
        return emb, res.sigma_n, force, force - ds.forces_n()

    cal_emb, _ = predict_embeddings(model, cal)
    fitted = fit_calibration(
        predict_embeddings(model, tr)[0],
        cues(val_emb, val_ds),
        cues(cal_emb, cal),
        level=cfg.calibration_level,
    )
    return fitted.to_payload()


def train(
    data_root: str | os.PathLike,
    out_path: str | os.PathLike,
    config: TrainConfig | None = None,
    progress: bool = True,
    on_epoch: Callable[[EpochRecord], None] | None = None,
    resume: bool = False,
    set_lr: float | None = None,
) -> TrainResult:
    """Train on `data_root`, write the checkpoint to `out_path` and its curve PNG beside it.

    After every epoch the full training state goes to `CKPT.state.pt` beside the checkpoint
    (perception.training.resume); `resume=True` continues from it (same options but for
    resume.RESUMABLE_FIELDS), so a run longer than one session goes on where it stopped.
    `set_lr` (resume only) continues at that learning rate: a manual step down when the
    plateau schedule has not fired; the schedule goes on from it and the history records
    every epoch's rate. `max_train_s` counts the time of this call only. `on_epoch` is called
    after each epoch (Optuna pruning hooks in there).
    """
    if set_lr is not None and not (resume and 0 < set_lr < 1):
        raise InvalidConfig("set_lr", set_lr, "a rate in (0, 1), given with resume")
    cfg = config or TrainConfig()
    t_start = time.perf_counter()
    torch.manual_seed(cfg.seed)
    torch.set_num_threads(cfg.thread_count)
    # Denormal floats (SiLU of large negative pre-activations) made a CPU training step ~100x
    # slower (measured: an epoch stalled in silu_backward); flush them to zero while training
    # only: it is process-wide CPU state (hypothesis, for one, refuses to run under it).
    torch.set_flush_denormal(True)
    try:
        return _train(data_root, out_path, cfg, progress, on_epoch, t_start, resume, set_lr)
    finally:
        torch.set_flush_denormal(False)


def _train(
    data_root,
    out_path,
    cfg: TrainConfig,
    progress: bool,
    on_epoch,
    t_start: float,
    resume: bool,
    set_lr: float | None,
) -> TrainResult:
    from perception.evaluation.plots import plot_training_curve

    check_checkpoint_path(out_path)
    dataset = load_dataset(data_root)
    split = make_split(dataset.records, cfg.split, cfg.seed)
    aug = AUGMENT_PRESETS[cfg.augment_preset] if cfg.augment else None
    size, roi = cfg.input_size_px, cfg.roi_half_width_m
    parts = [list(p) for p in split]
    if roi and "tip_px_per_m" not in dataset.optional_columns:
        raise InvalidConfig(
            "roi_half_width_m",
            roi,
            "0 for this dataset: labels.csv has no tip_u_px/tip_v_px/tip_px_per_m",
        )
    if roi:  # a ROI model is never asked about a hidden tip (the runtime says Unknown)
        parts = [select_estimable(dataset, p) for p in parts]
    flow = cfg.flow_channel
    train_ds = FrameTensorDataset(
        dataset, parts[0], size, aug, seed=cfg.seed, roi_half_width_m=roi,
        appearance_config=cfg.appearance, flow_channel=flow,
    )  # fmt: skip
    cal_idx: list[int] = []
    if cfg.calibrate:  # the calibration half never takes part in model selection
        parts[1], cal_idx = validation_halves(dataset.records, parts[1], cfg.seed)
    val_ds = FrameTensorDataset(dataset, parts[1], size, roi_half_width_m=roi, flow_channel=flow)
    test_ds = FrameTensorDataset(dataset, parts[2], size, roi_half_width_m=roi, flow_channel=flow)
    if len(train_ds) < 2 or len(val_ds) < 1:
        raise InvalidConfig("dataset", os.fspath(data_root), "large enough for train and val")

    model = ForceRegressor(cfg.network_config)
    initialised_from = None
    if cfg.init_checkpoint:
        initialised_from = _init_from_checkpoint(model, cfg)
    else:
        if cfg.pretrained_backbone:
            load_pretrained_backbone(model, cfg.pretrained_backbone)
        with torch.no_grad():
            model.head.fc2.bias.fill_(float(train_ds.forces_n().mean()))
    model = model.to(memory_format=torch.channels_last)
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr)
    sched = torch.optim.lr_scheduler.ReduceLROnPlateau(
        opt,
        mode="min",
        factor=cfg.plateau_factor,
        patience=cfg.plateau_patience_epochs,
        min_lr=cfg.min_lr,
    )
    train_loader = _loader(train_ds, cfg.batch_size, True, cfg.seed, cfg)
    val_loader = _loader(val_ds, 64, False, 0)

    history: list[EpochRecord] = []
    best_loss, best_epoch, best_state, wait = math.inf, 0, None, 0
    stopped_early = False
    state_file = state_path(out_path)
    elapsed_before_s, first_epoch = 0.0, 1
    if resume:
        st = load_train_state(state_file, cfg)
        model.load_state_dict(st["model"])
        opt.load_state_dict(st["optimizer"])
        sched.load_state_dict(st["scheduler"])
        history = [EpochRecord(*r) for r in st["history"]]
        best_loss, best_epoch, wait = float(st["best_loss"]), int(st["best_epoch"]), int(st["wait"])
        best_state = st["best_state"]
        stopped_early = bool(st["stopped_early"])
        elapsed_before_s = float(st["elapsed_s"])
        first_epoch = int(st["epoch"]) + 1
        _set_rng_state(st["rng"], train_loader, train_ds)
        if progress:
            print(f"resuming after epoch {st['epoch']} from {state_file}", file=sys.stderr)
        if set_lr is not None:
            _step_lr(opt, sched, set_lr, progress)
    bn_set = _precise_bn_set(dataset, parts[0], cfg)
    if resume and bn_set is not None and best_state is not None:
        # the saved best may have been validated otherwise (another version, BN setting):
        # measure it as the epochs to come will be (idempotent when it was)
        best_loss, best_state = _rescored_best(model, best_state, bn_set, val_loader, progress)
        sched.best = best_loss
    for epoch in range(first_epoch, cfg.epochs + 1):
        if stopped_early:
            break
        t0 = time.perf_counter()
        tr_loss, tr_mae = _run_epoch(model, train_loader, opt, progress, f"epoch {epoch} train")
        if bn_set is not None:
            _precise_batchnorm(model, bn_set)
        va_loss, va_mae = _run_epoch(model, val_loader, None, progress, f"epoch {epoch} val")
        lr = opt.param_groups[0]["lr"]
        rec = EpochRecord(epoch, tr_loss, tr_mae, va_loss, va_mae, lr, time.perf_counter() - t0)
        history.append(rec)
        if progress:
            print(
                f"epoch {epoch}: loss {tr_loss:.4f} mae {tr_mae:.3f} N | val loss "
                f"{va_loss:.4f} mae {va_mae:.3f} N | lr {lr:.2e}",
                file=sys.stderr,
            )
        sched.step(va_loss)
        if va_loss < best_loss:  # Keras EarlyStopping, min_delta 0
            best_loss, best_epoch, wait = va_loss, epoch, 0
            best_state = copy.deepcopy(model.state_dict())
        else:
            wait += 1
        if on_epoch is not None:
            on_epoch(rec)
        if wait >= cfg.early_stop_patience_epochs:
            stopped_early = True
        save_train_state(
            state_file,
            {
                "config": asdict(cfg),
                "epoch": epoch,
                "model": model.state_dict(),
                "optimizer": opt.state_dict(),
                "scheduler": sched.state_dict(),
                "history": [list(r) for r in history],
                "best_loss": best_loss,
                "best_epoch": best_epoch,
                "best_state": best_state,
                "wait": wait,
                "stopped_early": stopped_early,
                "elapsed_s": elapsed_before_s + time.perf_counter() - t_start,
                "rng": _rng_state(train_loader, train_ds),
            },
        )
        if stopped_early:
            break
        if cfg.max_train_s and time.perf_counter() - t_start > cfg.max_train_s:
            break
    if best_state is None:  # NaN every epoch: `va_loss < inf` never held
        raise TrainingDiverged([r.val_loss for r in history])
    model.load_state_dict(best_state)  # restore_best_weights=True; with precise BN already

    # Uncertainty gate: 95th percentile of MC-dropout sigma on the validation part.
    weights = head_weights(model)
    val_emb, val_pred = predict_embeddings(model, val_ds)
    sigma_val = mc_head(val_emb, weights, cfg.mc_samples, np.random.default_rng(cfg.seed)).sigma_n
    sigma_p95 = float(np.percentile(sigma_val, 95))
    uncertainty = None
    if cfg.calibrate:
        uncertainty = _calibrate(model, dataset, parts[0], val_ds, cal_idx, val_emb, cfg)
    test_err = np.zeros(0)
    if len(test_ds):
        _, test_pred = predict_embeddings(model, test_ds)
        # scored as the runtime reads it: the guardrails clip every estimate to the range
        test_err = np.clip(test_pred, 0.0, FORCE_RANGE_MAX_N) - test_ds.forces_n()
    test_mae = float(np.abs(test_err).mean()) if test_err.size else math.nan
    test_rmse = float(np.sqrt((test_err**2).mean())) if test_err.size else math.nan
    train_time = elapsed_before_s + time.perf_counter() - t_start

    out_path = os.fspath(out_path)
    recs = dataset.records
    training = {
        "config": asdict(cfg),
        "dataset_root": os.path.abspath(os.fspath(data_root)),
        "dataset_meta": dataset.manifest.get("meta", {}),
        "frames": {"train": len(train_ds), "val": len(val_ds), "test": len(test_ds)},
        "split": {
            "kind": cfg.split,
            "seed": cfg.seed,
            "test_sequences": sorted({recs[i].sequence_id for i in split.test}),
            "calibration_sequences": sorted({recs[i].sequence_id for i in cal_idx}),
        },
        "history": [list(r) for r in history],
        "history_fields": list(EpochRecord._fields),
        "best_epoch": best_epoch,
        "stopped_early": stopped_early,
        "train_time_s": train_time,
        "torch": str(torch.__version__),
        "threads": cfg.thread_count,  # not the pool's size now: a later step may resize it
        "initialised_from": initialised_from,
    }
    metrics = {
        "best_val_loss": best_loss,
        "val_mae_n": history[best_epoch - 1].val_mae_n,
        "val_mae_final_n": float(np.abs(val_pred - val_ds.forces_n()).mean()),
        "test_mae_n": test_mae,
        "test_rmse_n": test_rmse,
        "sigma_p95_n": sigma_p95,
    }
    save_checkpoint(
        out_path,
        model,
        size,
        sigma_p95,
        cfg.mc_samples,
        training,
        metrics,
        fp16=cfg.fp16_weights,
        roi_half_width_m=roi,
        uncertainty=uncertainty,
    )
    curve = os.path.splitext(out_path)[0] + "_curve.png"
    plot_training_curve(history, curve)
    return TrainResult(
        out_path,
        curve,
        tuple(history),
        best_epoch,
        best_loss,
        sigma_p95,
        test_mae,
        test_rmse,
        train_time,
        stopped_early,
    )
