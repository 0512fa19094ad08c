"""`silsim train`: train the force regressor on a dataset (optionally an Optuna search)."""

from __future__ import annotations

import argparse
import json
import math

__all__ = ["add_arguments", "main"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from perception.data.augment import AUGMENT_PRESETS
    from perception.model.network import INPUT_NORMS
    from perception.training.train import TrainConfig

    d = TrainConfig()
    parser.add_argument("--data", required=True, help="dataset folder (holds labels.csv)")
    parser.add_argument("--out", required=True, help="checkpoint file to write (.pt)")
    parser.add_argument(
        "--size",
        type=int,
        default=d.input_size_px,
        help=f"input size [px], multiple of 32 (default {d.input_size_px})",
    )
    parser.add_argument("--epochs", type=int, default=d.epochs, help="maximum epochs")
    parser.add_argument("--batch-size", type=int, default=d.batch_size)
    parser.add_argument(
        "--lr",
        type=float,
        default=d.lr,
        help=f"Adam learning rate (default {d.lr:g}: from scratch)",
    )
    parser.add_argument("--seed", type=int, default=d.seed)
    parser.add_argument(
        "--split",
        choices=("sequence", "frame"),
        default=d.split,
        help="60/20/20 by sequence (default) or by random frame (the paper's)",
    )
    parser.add_argument(
        "--patience",
        type=int,
        default=d.early_stop_patience_epochs,
        help="early-stopping patience [epochs]",
    )
    parser.add_argument("--no-augment", action="store_true", help="train without augmentation")
    parser.add_argument(
        "--augment-preset",
        choices=AUGMENT_PRESETS,
        default=d.augment_preset,
        help="the augmentation ranges: the paper's, rigid (rotation and mirror only) or "
        "rigid-light (rigid and a brightness gain that never clips; "
        f"perception/data/augment.py; default {d.augment_preset})",
    )
    parser.add_argument(
        "--calibrate",
        action="store_true",
        help="early-stop on half the validation sequences and fit the calibrated uncertainty "
        "(conformal sigma and gate) on the other half, never seen by model selection",
    )
    parser.add_argument(
        "--roi-mm",
        type=float,
        default=0.0,
        metavar="HALF_WIDTH",
        help="train on tip-centred crops of this half width [mm] of tissue at the tip's depth "
        "(the robot view's one-estimate-per-instrument path; needs the tip_u_px/tip_v_px/"
        "tip_px_per_m columns); 0: full frames (default)",
    )
    parser.add_argument("--threads", type=int, default=0, help="torch threads (0: every core)")
    parser.add_argument(
        "--precise-bn-batches",
        type=int,
        default=d.precise_bn_batches,
        metavar="N",
        help="before each validation, recompute the BatchNorm statistics over N batches of 32 "
        f"unaugmented training crops (default {d.precise_bn_batches}; 0: keep training's EMA)",
    )
    parser.add_argument(
        "--appearance-p",
        type=float,
        default=d.appearance_p,
        metavar="P",
        help="give this share of training crops one nuisance (haze, stains, highlights or a "
        "cut-out; perception.data.appearance), against smoke, blood, glare and occluders "
        f"(default {d.appearance_p:g})",
    )
    parser.add_argument(
        "--appearance-weights",
        type=_weights,
        default=None,
        metavar="H,S,L,C",
        help="draw the nuisance kinds in these proportions (haze, stains, highlights, "
        "cut-outs; e.g. 3,1,1,1 for a haze-heavy mix; default: equal)",
    )
    parser.add_argument(
        "--oversample-from-n",
        type=float,
        default=d.oversample_from_n,
        metavar="F",
        help="draw training frames at or above F newtons --oversample-factor times as often "
        "(the top of the range is a small share of the frames; default: off)",
    )
    parser.add_argument(
        "--oversample-factor",
        type=float,
        default=d.oversample_factor,
        metavar="K",
        help=f"how much more often (default {d.oversample_factor:g}; > 1 with --oversample-from-n)",
    )
    parser.add_argument(
        "--init-from",
        default="",
        metavar="CKPT",
        help="start from this checkpoint's weights (fine-tuning; same --size and --roi-mm)",
    )
    parser.add_argument(
        "--input-norm",
        choices=INPUT_NORMS,
        default=d.input_norm,
        help="normalise the input by the ImageNet mean/std, or each crop by its own "
        f"statistics (invariant to a flat haze; default {d.input_norm})",
    )
    parser.add_argument(
        "--flow-channel",
        action="store_true",
        help="the OF-2 comparator: optical-flow magnitude from the track's previous frame as a "
        "4th input channel (from an RGB --init-from its weights start at zero)",
    )
    parser.add_argument("--fp32", action="store_true", help="store fp32 weights (default fp16)")
    parser.add_argument(
        "--pretrained-backbone",
        default="",
        help="local backbone state-dict file to start from (never downloaded)",
    )
    parser.add_argument(
        "--max-minutes",
        type=float,
        default=0.0,
        help="wall-clock budget; stops after the epoch that exceeds it",
    )
    parser.add_argument(
        "--optuna-trials",
        type=int,
        default=0,
        help="run an Optuna search of this many trials (paper's ranges)",
    )
    parser.add_argument(
        "--optuna-storage", default=None, help="Optuna RDB URL (default sqlite:///CKPT_optuna.db)"
    )
    parser.add_argument(
        "--resume",
        action="store_true",
        help="continue the run whose state is beside --out (CKPT.state.pt, written every "
        "epoch): same options, --epochs/--max-minutes/--threads/--precise-bn-batches may change",
    )
    parser.add_argument(
        "--set-lr",
        type=float,
        default=None,
        metavar="RATE",
        help="with --resume: continue at this learning rate (a manual step down; the plateau "
        "schedule goes on from it)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON summary on stdout")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")


def _weights(text: str) -> tuple[float, ...]:
    """`--appearance-weights`' value: comma-separated numbers, one per nuisance kind."""
    from perception.data.appearance import APPEARANCE_KINDS

    try:
        w = tuple(float(x) for x in text.split(","))
    except ValueError:
        w = ()
    if len(w) != len(APPEARANCE_KINDS):
        raise argparse.ArgumentTypeError(
            f"{text!r}: give {len(APPEARANCE_KINDS)} comma-separated numbers "
            f"({', '.join(APPEARANCE_KINDS)})"
        )
    return w


def _clean(x: float) -> float | None:
    return None if isinstance(x, float) and not math.isfinite(x) else x


def main(args: argparse.Namespace) -> int:
    from perception.training.train import TrainConfig, train

    cfg = TrainConfig(
        input_size_px=args.size,
        epochs=args.epochs,
        batch_size=args.batch_size,
        lr=args.lr,
        min_lr=min(1e-6, args.lr),
        seed=args.seed,
        split=args.split,
        early_stop_patience_epochs=args.patience,
        augment=not args.no_augment,
        augment_preset=args.augment_preset,
        threads=args.threads,
        fp16_weights=not args.fp32,
        pretrained_backbone=args.pretrained_backbone,
        max_train_s=60.0 * args.max_minutes,
        roi_half_width_m=args.roi_mm / 1000.0,
        calibrate=args.calibrate,
        precise_bn_batches=args.precise_bn_batches,
        appearance_p=args.appearance_p,
        appearance_weights=args.appearance_weights,
        oversample_from_n=args.oversample_from_n,
        oversample_factor=args.oversample_factor,
        init_checkpoint=args.init_from,
        input_norm=args.input_norm,
        flow_channel=args.flow_channel,
    )
    progress = not args.quiet
    if args.optuna_trials:
        from perception.training.tune import tune

        res = tune(
            args.data,
            args.out,
            args.optuna_trials,
            args.optuna_storage,
            base=cfg,
            progress=progress,
        )
        summary = {
            "checkpoint": res.checkpoint_path,
            "best_params": res.best_params,
            "best_val_loss": res.best_val_loss,
            "n_trials": res.n_trials,
            "storage": res.storage,
            "study": res.study_name,
        }
    else:
        r = train(
            args.data, args.out, cfg, progress=progress, resume=args.resume, set_lr=args.set_lr
        )
        summary = {
            "checkpoint": r.checkpoint_path,
            "curve_png": r.curve_png,
            "epochs_run": len(r.history),
            "best_epoch": r.best_epoch,
            "best_val_loss": r.best_val_loss,
            "sigma_p95_n": r.sigma_p95_n,
            "test_mae_n": _clean(r.test_mae_n),
            "test_rmse_n": _clean(r.test_rmse_n),
            "train_time_s": r.train_time_s,
            "stopped_early": r.stopped_early,
        }
    if args.json:
        print(json.dumps(summary))
    else:
        for k, v in summary.items():
            print(f"{k}: {v}")
    return 0
