"""`silsim evaluate`: metrics, plots, baselines and (--perturb) stress tests of a checkpoint."""

from __future__ import annotations

import argparse
import json
import sys

__all__ = ["add_arguments", "main"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--data", required=True, help="dataset folder (holds labels.csv)")
    from perception.runtime.estimator import BACKENDS
    from perception.runtime.shipped import SHIPPED_CHECKPOINT

    parser.add_argument(
        "--model",
        default=str(SHIPPED_CHECKPOINT),
        help="checkpoint file (.pt) (default: the shipped model)",
    )
    parser.add_argument("--out", required=True, help="folder for metrics.json and the PNGs")
    parser.add_argument(
        "--split",
        default="test",
        choices=("test", "val", "train", "all"),
        help="part of the checkpoint's split to evaluate (all: every frame)",
    )
    parser.add_argument(
        "--perturb", action="store_true", help="also run the stress tests (5 kinds x 3 levels)"
    )
    parser.add_argument(
        "--perturb-frames",
        type=int,
        default=0,
        help="frames per stress condition (0: the whole part)",
    )
    parser.add_argument("--backend", default="auto", choices=BACKENDS)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=0, help="threads (0: every core)")
    parser.add_argument("--no-baselines", action="store_true", help="skip the classical baselines")
    parser.add_argument(
        "--comparators",
        default="",
        help="comma list of the study's comparators to score beside the CNN on the same "
        "split: flow_ridge, contour_ridge, tcn5, of2 (or 'all': of2 too when --of2-model is "
        "given); writes metrics.json['comparators']",
    )
    parser.add_argument(
        "--of2-model",
        default="",
        metavar="CKPT",
        help="the OF-2 comparator's checkpoint (`silsim train --flow-channel`)",
    )
    parser.add_argument(
        "--of2-control",
        default="",
        metavar="CKPT",
        help="OF-2's control: the same fine-tune without --flow-channel (scored beside it)",
    )
    parser.add_argument(
        "--comparator-seeds", type=int, default=5, help="seeds of TCN-5 (default 5)"
    )
    parser.add_argument(
        "--ood-data",
        default="",
        help="another data set whose frames are out of distribution for the model (e.g. the "
        "bench set for a robot-view model): the gate's catch rate there",
    )
    parser.add_argument(
        "--test-time-mirror",
        choices=("on", "off"),
        help="read each crop with its left-right mirror or not, on the checkpoint's "
        "calibration for that reading (default: as the checkpoint asks; off: the live loop's)",
    )
    parser.add_argument("--json", action="store_true", help="print the summary table as JSON")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")


def main(args: argparse.Namespace) -> int:
    from perception.evaluation.comparators import COMPARATORS, TRAINED_HERE
    from perception.evaluation.evaluate import EvaluateConfig, evaluate

    names = tuple(c for c in args.comparators.split(",") if c)
    if names == ("all",):
        names = COMPARATORS if args.of2_model else TRAINED_HERE
    cfg = EvaluateConfig(
        part=args.split,
        perturb=args.perturb,
        seed=args.seed,
        backend=args.backend,
        perturb_max_frames=args.perturb_frames,
        baselines=not args.no_baselines,
        progress=not args.quiet,
        threads=args.threads,
        comparators=names,
        ood_data=args.ood_data,
        comparator_seeds=args.comparator_seeds,
        of2_model=args.of2_model,
        of2_control=args.of2_control,
        test_time_mirror=None if args.test_time_mirror is None else args.test_time_mirror == "on",
    )
    rep = evaluate(args.data, args.model, args.out, cfg)
    scene = rep.metrics["scene"]
    if None not in scene.values() and scene["data"] != scene["trained_on"]:
        print(
            f"silsim evaluate: note: the model was trained on the {scene['trained_on']} scene "
            f"and these frames are the {scene['data']} scene's: out of its distribution",
            file=sys.stderr,
        )
    # cross-specimen's target bounds the ratio to the floor; in specimen the floor is ~0 and
    # the ratio says little
    ratios = rep.metrics["ci95"] if "oracle_floor_mae_n" in rep.metrics else {}
    summary = {
        "metrics": rep.metrics_path,
        "plots": rep.plots,
        "table": rep.metrics["table"],
        "regime": rep.metrics["regime"],
        "uncertainty": rep.metrics["uncertainty"],
        "warning_bands": rep.metrics["warning_bands"],
        "oracle_floor_mae_n": rep.metrics.get("oracle_floor_mae_n"),
        "floor_ratio": ratios.get("floor_ratio"),
        "floor_ratio_by_sequence": ratios.get("floor_ratio_by_sequence"),
        "depth_oracle": _oracle_summary(rep.metrics.get("oracle_floor")),
        "comparators": rep.metrics.get("comparators", {}).get("table", []),
        "perturbations": [
            {k: r[k] for k in ("kind", "level", "mae_n")}
            for r in rep.metrics.get("perturbations", [])
        ],
    }
    if args.json:
        print(json.dumps(summary))
        return 0
    print(f"metrics: {rep.metrics_path}")
    cols = ("model", "mae_n", "rmse_n", "mdae_n", "r2", "miss_red", "false_red")
    print("  ".join(f"{c:>10}" for c in cols))
    for row in rep.metrics["table"]:
        print("  ".join(f"{_fmt(row[c]):>10}" for c in cols))
    w = summary["warning_bands"]
    print(
        f"as the interface shows it (a withheld number warns): Miss-Red "
        f"{w['miss_red']['k']}/{w['miss_red']['n']}, warned while not Red "
        f"{w['false_warning']['k']}/{w['false_warning']['n']}"
    )
    if summary["depth_oracle"]:
        o = summary["depth_oracle"]
        print(
            f"depth oracle on these frames: MAE {_fmt(o['mae_n'])} N, Miss-Red "
            f"{o['miss_red']['k']}/{o['miss_red']['n']}, False-Red {_fmt(o['false_red']['rate'])}"
        )
    if summary["floor_ratio"]:
        r = summary["floor_ratio"]
        print(
            f"model MAE / the depth oracle's: {r['estimate']:.2f} x ({100 * r['level']:.0f} % CI "
            f"{r['low']:.2f}-{r['high']:.2f}; the cross-specimen target: <= 1.2 x)"
        )
    if summary["floor_ratio_by_sequence"]:
        r = summary["floor_ratio_by_sequence"]
        print(
            f"  resampling whole sequences ({r['n_blocks']}, each its own draw): "
            f"{100 * r['level']:.0f} % CI {r['low']:.2f}-{r['high']:.2f}"
        )
    for r in summary["comparators"]:
        print(
            f"{r['model']:>14}: median MAE across sequences {_fmt(r['median_seq_mae_n'])} N, "
            f"Wilcoxon vs CNN p {_fmt(r['wilcoxon_p'])}, r {_fmt(r['effect_r'])}"
        )
    for r in summary["perturbations"]:
        print(f"{r['kind']:>12} {r['level']:>5g}: MAE {_fmt(r['mae_n'])} N")
    return 0


def _oracle_summary(floor: dict | None) -> dict | None:
    """What a reader of exact indentation depth scores on the same frames (None: no depths)."""
    if not floor:
        return None
    return {k: floor[k] for k in ("mae_n", "miss_red", "false_red")}


def _fmt(v: object) -> str:
    if v is None:
        return "n/a"
    return f"{v:.4f}" if isinstance(v, float) else str(v)
