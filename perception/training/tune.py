"""Hyper-parameter search with Optuna over the paper's ranges (section 2.3).

Batch size 16-64, learning rate 5e-6..5e-4 (log), early-stopping patience 5-25, epochs
50-200; objective: best validation MSE. The study lives in an Optuna RDB storage: an SQLite
file beside the checkpoint by default (`sqlite:///...`), or any URL Optuna accepts (e.g.
`postgresql://...`), so several machines can share one study. Trials are pruned by the median
rule on the per-epoch validation loss. The best trial's checkpoint is copied to `out_path`.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
from dataclasses import dataclass
from typing import NamedTuple

from perception.errors import InvalidConfig
from perception.training.train import TrainConfig, train

__all__ = ["SearchSpace", "TuneResult", "default_storage", "tune"]


@dataclass(frozen=True)
class SearchSpace:
    """Inclusive ranges searched (the paper's by default)."""

    batch_size: tuple[int, int] = (16, 64)
    lr: tuple[float, float] = (5e-6, 5e-4)
    early_stop_patience_epochs: tuple[int, int] = (5, 25)
    epochs: tuple[int, int] = (50, 200)

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            lo, hi = getattr(self, f.name)
            if not 0 < lo <= hi:
                raise InvalidConfig(f.name, (lo, hi), "a range 0 < low <= high")


class TuneResult(NamedTuple):
    """Outcome of a search: best trial's checkpoint, parameters and validation MSE [N^2]."""

    checkpoint_path: str
    best_params: dict
    best_val_loss: float
    n_trials: int
    storage: str
    study_name: str


def default_storage(out_path: str) -> str:
    """SQLite file beside the checkpoint: CKPT_optuna.db."""
    return "sqlite:///" + os.path.abspath(os.path.splitext(out_path)[0] + "_optuna.db")


def tune(
    data_root: str,
    out_path: str,
    n_trials: int,
    storage: str | None = None,
    study_name: str = "silsim-force",
    base: TrainConfig | None = None,
    space: SearchSpace | None = None,
    progress: bool = True,
) -> TuneResult:
    """Run `n_trials` more trials (the study may already hold some) and keep the best."""
    import optuna

    if n_trials < 1:
        raise InvalidConfig("optuna_trials", n_trials, "an integer >= 1")
    base = base or TrainConfig()
    space = space or SearchSpace()
    out_path = os.fspath(out_path)
    storage = storage or default_storage(out_path)
    try:
        study = optuna.create_study(
            study_name=study_name,
            storage=storage,
            direction="minimize",
            load_if_exists=True,
            sampler=optuna.samplers.TPESampler(seed=base.seed),
            pruner=optuna.pruners.MedianPruner(n_startup_trials=2, n_warmup_steps=3),
        )
    except Exception as exc:  # bad URL, unreachable database, missing driver
        raise InvalidConfig(
            "optuna_storage", storage, f"an Optuna RDB URL such as sqlite:///study.db ({exc})"
        ) from exc
    stem = os.path.splitext(out_path)[0]

    def objective(trial: optuna.Trial) -> float:
        cfg = dataclasses.replace(
            base,
            batch_size=trial.suggest_int("batch_size", *space.batch_size),
            lr=trial.suggest_float("lr", *space.lr, log=True),
            early_stop_patience_epochs=trial.suggest_int(
                "early_stop_patience_epochs", *space.early_stop_patience_epochs
            ),
            epochs=trial.suggest_int("epochs", *space.epochs),
        )
        cfg = dataclasses.replace(cfg, min_lr=min(cfg.min_lr, cfg.lr))
        ckpt = f"{stem}_trial{trial.number}.pt"
        trial.set_user_attr("checkpoint", os.path.abspath(ckpt))

        def report(rec) -> None:
            trial.report(rec.val_loss, rec.epoch)
            if trial.should_prune():
                raise optuna.TrialPruned()

        result = train(data_root, ckpt, cfg, progress=progress, on_epoch=report)
        trial.set_user_attr("test_mae_n", result.test_mae_n)
        return result.best_val_loss

    if not progress:
        optuna.logging.set_verbosity(optuna.logging.WARNING)
    study.optimize(objective, n_trials=n_trials)
    best = study.best_trial
    best_ckpt = best.user_attrs.get("checkpoint", "")
    if os.path.isfile(best_ckpt) and os.path.abspath(best_ckpt) != os.path.abspath(out_path):
        shutil.copyfile(best_ckpt, out_path)
        curve = os.path.splitext(best_ckpt)[0] + "_curve.png"
        if os.path.isfile(curve):
            shutil.copyfile(curve, stem + "_curve.png")
    return TuneResult(
        out_path if os.path.isfile(out_path) else best_ckpt,
        dict(best.params),
        float(best.value),
        len(study.trials),
        storage,
        study_name,
    )
