"""Evaluation of a checkpoint on a dataset part: metrics.json, PNG plots, baselines, stress tests.

The part (default `test`) is rebuilt from the split recorded in the checkpoint (kind, seed), so
the held-out sequences are exactly those never trained on; `all` evaluates every frame (a
separate held-out dataset). Estimates are the runtime's: preprocess, backbone, MC head,
clipped to [0, 5] N; metrics use that number even when the gate withholds it (the withheld
fraction is reported beside, and `warning_bands` gives Miss-Red and the false warnings as the
interface shows them: a withheld number warns). Baselines are fitted on the training part of
the same split.

Top level of metrics.json (the contract): `mae_n`, `r2`, `miss_red`, `false_red`,
`median_seq_mae_n`, `regime` (the data set's tissue regime) and, for `cross-specimen`,
`oracle_floor_mae_n` (the depth-oracle floor on the same frames,
perception.evaluation.oracle_floor) beside them; `ci95` holds 1 s block-bootstrap intervals
of MAE, RMSE, R2, bias, the proportional-bias slope and, where the frames record depth,
`floor_ratio`: the model's MAE over the depth oracle's, both drawn from the same blocks, and
`floor_ratio_by_sequence`, the same ratio resampling whole sequences (each its own stiffness
draw in cross-specimen, so the spread between test sets, which 1 s blocks do not carry).
A model trained on tip-centred crops is fed the runtime's ROI crops; frames whose tip it
cannot see are not estimated (Unknown) and are counted apart (`unknown_frames`). OUT is
written once everything is measured: a run that fails or is interrupted leaves it as it was.
"""

from __future__ import annotations

import json
import math
import os
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from haptics.bands import FORCE_RANGE_MAX_N, GREEN_MAX_N, RED_MIN_N
from perception.data.dataset import ForceDataset, load_dataset
from perception.data.perturb import PERTURBATIONS, perturb
from perception.data.splits import make_split
from perception.errors import CheckpointError, InvalidConfig, SplitError, check_seed
from perception.evaluation import metrics as M
from perception.evaluation.baselines import BASELINES, fit_baseline, image_features
from perception.evaluation.bootstrap import (
    block_bootstrap_ci,
    block_bootstrap_ratio,
    sequence_bootstrap_ratio,
)
from perception.evaluation.calibrate import gate_report
from perception.evaluation.oracle_floor import oracle_estimates, score_oracle
from perception.model.checkpoint import load_checkpoint
from perception.runtime.estimator import ForceEstimator
from perception.runtime.guardrails import apply_guardrails
from perception.runtime.preprocess import preprocess_frame
from perception.runtime.roi import TipStatus, TipView

__all__ = [
    "PARTS",
    "EvaluateConfig",
    "EvaluationReport",
    "dataset_regime",
    "evaluate",
    "summarise",
    "to_jsonable",
    "training_split_spec",
]

PARTS = ("test", "val", "train", "all")


@dataclass(frozen=True)
class EvaluateConfig:
    """What to evaluate and how."""

    part: str = "test"
    perturb: bool = False
    seed: int = 0
    backend: str = "auto"
    batch_size: int = 32
    perturb_max_frames: int = 0  # 0: every frame of the part
    baselines: bool = True
    baseline_size_px: int = 128
    comparators: tuple[str, ...] = ()  # perception.evaluation.comparators.COMPARATORS
    comparator_seeds: int = 5
    of2_model: str = ""  # the OF-2 comparator's checkpoint (`silsim train --flow-channel`)
    of2_control: str = ""  # its control: the same fine-tune without the flow channel
    ood_data: str = ""  # another data set whose frames are out of distribution for the model
    tolerance_n: float = 0.5  # |error| the gate should catch [N]
    progress: bool = True
    threads: int = 0  # 0: every core
    test_time_mirror: bool | None = None  # None: as the checkpoint asks (ForceEstimator)

    def __post_init__(self) -> None:
        if self.part not in PARTS:
            raise InvalidConfig("split", self.part, f"one of {', '.join(PARTS)}")
        if self.batch_size < 1 or self.perturb_max_frames < 0:
            raise InvalidConfig(
                "batch_size/perturb_max_frames",
                (self.batch_size, self.perturb_max_frames),
                ">= 1 / >= 0",
            )
        if self.threads < 0:
            raise InvalidConfig("threads", self.threads, "an integer >= 0 (0: every core)")
        check_seed(self.seed)
        if self.comparators:
            if self.part != "test":  # found before the evaluation, not after it
                raise InvalidConfig(
                    "split", self.part, "test (comparators fit on the training part)"
                )
            _ = self.comparator_config  # raises for an unknown name or a missing OF-2 model

    @property
    def comparator_config(self):
        """The comparators' configuration (perception.evaluation.comparators)."""
        from perception.evaluation.comparators import ComparatorConfig

        return ComparatorConfig(
            which=self.comparators, seeds=self.comparator_seeds, seed=self.seed,
            progress=self.progress, of2_model=self.of2_model, of2_control=self.of2_control,
        )  # fmt: skip


class EvaluationReport(NamedTuple):
    """Where the results went and the metrics themselves (as written to metrics.json)."""

    metrics_path: str
    plots: list[str]
    metrics: dict[str, Any]


def to_jsonable(obj: Any) -> Any:
    """NamedTuples -> dicts, numpy -> Python, NaN/inf -> None (strict JSON)."""
    if hasattr(obj, "_asdict"):
        return {k: to_jsonable(v) for k, v in obj._asdict().items()}
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if hasattr(obj, "value") and isinstance(getattr(obj, "value", None), str):
        return obj.value  # enums
    return obj


def summarise(
    t_s: np.ndarray, y: np.ndarray, p: np.ndarray, seq: np.ndarray, track: np.ndarray
) -> dict[str, Any]:
    """Every metric of the paper for one estimator on one part: per-sequence figures by
    sequence (the study's unit), time-series figures (lag, crossings) by track (one series
    per sequence and instrument)."""
    per_seq = M.per_sequence_metrics(y, p, seq)
    xcorr = {}
    for s in dict.fromkeys(track.tolist()):
        m = track == s
        order = np.argsort(t_s[m], kind="stable")
        dt = float(np.median(np.diff(t_s[m][order]))) if m.sum() > 1 else math.nan
        xcorr[s] = M.cross_correlation(y[m][order], p[m][order], dt)
    return {
        "regression": M.regression_metrics(y, p),
        "median_across_sequences": {
            "mae_n": float(np.median([r.mae for r in per_seq.values()])),
            "rmse_n": float(np.median([r.rmse for r in per_seq.values()])),
            "r2": float(np.nanmedian([r.r2 for r in per_seq.values()]))
            if any(np.isfinite(r.r2) for r in per_seq.values())
            else math.nan,
            "n_sequences": len(per_seq),
        },
        "bands": M.band_metrics(y, p),
        "crossing_lag": {
            f"{thr:.1f}": M.crossing_lags(t_s, y, p, track, thr) for thr in (GREEN_MAX_N, RED_MIN_N)
        },
        "calibration": M.calibration_deciles(y, p),
        "bland_altman": M.bland_altman(y, p),
        "cross_correlation": {
            "median_peak_r": float(np.nanmedian([c.peak_r for c in xcorr.values()]))
            if any(np.isfinite(c.peak_r) for c in xcorr.values())
            else math.nan,
            "median_lag_s": float(np.nanmedian([c.lag_s for c in xcorr.values()]))
            if any(np.isfinite(c.lag_s) for c in xcorr.values())
            else math.nan,
            "per_track": xcorr,
        },
        "per_bin": M.per_bin_errors(y, p),
        "per_sequence": per_seq,
    }


def dataset_regime(ds: ForceDataset) -> str:
    """The tissue regime a data set was made in ("specimen", "cross-specimen", "unknown").

    Bench sets made before the regime option drew stiffness per sequence: cross-specimen.
    """
    meta = ds.manifest.get("meta", {})
    if "regime" in meta:
        return str(meta["regime"])
    if meta.get("generator") == "perception.data.generation":
        return "cross-specimen"
    return "unknown"


SCENE_OF_GENERATOR = {"dataset_gen": "bench", "generation": "bench", "robot_generation": "robot"}
"""The scene of a data set whose manifest predates its `scene` field, by the last part of its
generator's module name (`dataset_gen`: the bench generator's earlier name)."""


def recorded_scene(meta: dict) -> str | None:
    """The scene a data set (or a model's training set) was recorded in: its manifest's
    `scene`, else its generator's; None when neither says."""
    if "scene" in meta:
        return str(meta["scene"])
    return SCENE_OF_GENERATOR.get(str(meta.get("generator", "")).rsplit(".", 1)[-1])


def _tip_view(r) -> TipView:
    return TipView(r.tip_u_px, r.tip_v_px, r.tip_visible, r.tip_px_per_m)


def _iter_inputs(est: ForceEstimator, ds: ForceDataset, idx: list[int], roi: bool):
    """(index, network input or None when its tip is Unknown) for each frame, lazily."""
    for i in idx:
        if not roi:
            yield i, ds.image(i)
            continue
        crops, status = est.tip_crops(ds.image(i), {"tip": _tip_view(ds.records[i])})
        yield i, crops["tip"] if status["tip"] is TipStatus.OK else None


def _inputs(est: ForceEstimator, ds: ForceDataset, idx: list[int], roi: bool, progress: bool):
    """(estimated indices, their network inputs, indices whose tip is Unknown)."""
    keep, images, unknown = [], [], []
    for i, im in _progress(_iter_inputs(est, ds, idx, roi), len(idx), "read", progress):
        if im is None:
            unknown.append(i)
        else:
            keep.append(i)
            images.append(im)
    return keep, images, unknown


def _progress(it, total: int, desc: str, on: bool):
    from tqdm import tqdm

    return tqdm(it, total=total, desc=desc, file=sys.stderr, disable=not on, leave=False)


def _predict(
    est: ForceEstimator, images: Sequence[np.ndarray], batch: int, desc: str, progress: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Clipped force, sigma and withheld flag of every image (runtime path)."""
    forces, sigmas, withheld = [], [], []
    starts = range(0, len(images), batch)
    for a in _progress(starts, len(starts), desc, progress):
        x = np.stack([preprocess_frame(im, est.size_px) for im in images[a : a + batch]])
        f, s = est.raw(x)
        for fi, si in zip(f, s, strict=True):
            g = apply_guardrails(fi, si, 0.0, est.guardrails)
            forces.append(g.force_n)
            sigmas.append(g.sigma_n)
            withheld.append(g.withheld)
    forces = np.array(forces)
    if bad := int(np.count_nonzero(~np.isfinite(forces))):  # the guardrail's Unknown: NaN
        raise CheckpointError(
            est.checkpoint.path,
            f"the network gave {bad} non-finite output(s) on {len(forces)} crops",
        )
    return forces, np.array(sigmas), np.array(withheld, bool)


def training_split_spec(ck) -> tuple[str, int]:
    """(kind, seed) of the split a checkpoint was trained on (`make_split`'s arguments)."""
    sp = ck.training.get("split", {})
    return sp.get("kind", "sequence"), int(sp.get("seed", 0))


def _part_indices(ds: ForceDataset, ck, part: str) -> tuple[list[int], list[int], dict]:
    if part == "all":
        return list(range(len(ds))), [], {"part": "all"}
    sp = ck.training.get("split", {})
    kind, seed = training_split_spec(ck)
    split = make_split(ds.records, kind, seed)
    idx = list(split.part(part))
    info = {"part": part, "kind": kind, "seed": seed}
    if kind == "sequence" and part == "test" and "test_sequences" in sp:
        here = sorted({ds.records[i].sequence_id for i in idx})
        info["matches_training_split"] = here == sorted(sp["test_sequences"])
        same_root = os.path.abspath(ds.root) == ck.training.get("dataset_root")
        if same_root and not info["matches_training_split"]:
            raise SplitError(
                "the test sequences differ from those recorded at training "
                "(dataset changed since?); use --split all on a new dataset"
            )
    if not idx:
        raise SplitError(f"the {part} part is empty", PARTS)
    return idx, list(split.train), info


def evaluate(
    data_root: str, checkpoint_path: str, out_dir: str, config: EvaluateConfig | None = None
) -> EvaluationReport:
    """Evaluate and write OUT/metrics.json and the PNG plots."""
    from perception.evaluation import plots

    cfg = config or EvaluateConfig()
    ck = load_checkpoint(checkpoint_path)
    ds = load_dataset(data_root)
    # used at the end (after the perturbations: most of the run), so read first
    ood = load_dataset(cfg.ood_data) if cfg.ood_data else None
    for other in (cfg.of2_model, cfg.of2_control):
        if other:
            load_checkpoint(other)
    idx, train_idx, split_info = _part_indices(ds, ck, cfg.part)
    est = ForceEstimator(
        ck, cfg.backend, seed=cfg.seed, threads=cfg.threads, test_time_mirror=cfg.test_time_mirror
    )
    with _out_folder(out_dir):
        roi = ck.roi_half_width_m > 0
        idx, images, unknown = _inputs(est, ds, idx, roi, cfg.progress)
        if not idx:
            raise SplitError(f"no frame of the {cfg.part} part shows its tip (all Unknown)")
        rec = [ds.records[i] for i in idx]
        y = np.array([r.force_n for r in rec])
        t = np.array([r.t_s for r in rec])
        seq = np.array([r.sequence_id for r in rec])
        track = np.array([r.track_id for r in rec])
        p, sigma, withheld = _predict(est, images, cfg.batch_size, "estimate", cfg.progress)
        cnn = summarise(t, y, p, seq, track)
        regime = dataset_regime(ds)
        out: dict[str, Any] = {
            "mae_n": cnn["regression"].mae,
            "r2": cnn["regression"].r2,
            "miss_red": cnn["bands"].miss_red.rate,
            "false_red": cnn["bands"].false_red.rate,
            "median_seq_mae_n": cnn["median_across_sequences"]["mae_n"],
            "regime": regime,
            "scene": {
                "data": recorded_scene(ds.manifest.get("meta", {})),
                "trained_on": recorded_scene(ck.training.get("dataset_meta", {})),
            },
            "ci95": block_bootstrap_ci(t, seq, y, p, seed=cfg.seed),
            "checkpoint": os.path.abspath(checkpoint_path),
            "dataset": os.path.abspath(data_root),
            "split": split_info,
            "n_frames": len(idx),
            "unknown_frames": len(unknown),
            "roi_half_width_m": ck.roi_half_width_m,
            "backend": est.backend,
            "test_time_mirror": est.test_time_mirror,
            "input_size_px": ck.input_size_px,
            "sigma_gate_n": est.guardrails.sigma_gate_n,  # the gate applied: calibrated if fitted
            "withheld_fraction": float(withheld.mean()),
            "warning_bands": M.warning_rates(y, withheld),
            "sigma_median_n": float(np.median(sigma)),
            "cnn": cnn,
        }
        oracle = _depth_oracle(ds, train_idx, idx)
        if oracle is not None:
            floor, oracle_n = oracle
            out["oracle_floor"] = floor
            if regime == "cross-specimen":
                out["oracle_floor_mae_n"] = floor.mae_n
            ratios = _floor_ratios(t, seq, y, p, oracle_n, cfg.seed)
            if ratios is not None:
                out["ci95"]["floor_ratio"], out["ci95"]["floor_ratio_by_sequence"] = ratios
        if cfg.baselines and train_idx:
            size = cfg.baseline_size_px
            fit = [
                (i, image_features(im, size))
                for i, im in _progress(
                    _iter_inputs(est, ds, train_idx, roi),
                    len(train_idx),
                    "baseline features",
                    cfg.progress,
                )
                if im is not None
            ]
            f_train = np.array([f for _, f in fit])
            f_eval = np.array([image_features(im, size) for im in images])
            y_train = np.array([ds.records[i].force_n for i, _ in fit])
            out["baselines"] = {}
            for name, degree in BASELINES.items():
                model = fit_baseline(f_train, y_train, degree)
                pb = np.clip(model.predict(f_eval), 0.0, FORCE_RANGE_MAX_N)
                out["baselines"][name] = summarise(t, y, pb, seq, track)
        out["uncertainty"] = {
            "method": est.checkpoint.uncertainty["method"]
            if est.calibrated is not None
            else "mc-dropout-p95",
            "held_out": _gate(est, p, sigma, y, cfg),
        }
        if ood is not None:
            out["uncertainty"]["ood"] = _ood(est, ood, cfg, roi)
        if cfg.comparators:
            out["comparators"] = _comparators(est, ds, ck, cfg, idx, p, roi)
        if cfg.perturb:
            out["perturbations"] = _stress(est, images, y, cfg)
        # written once everything is measured: a run that fails on the way leaves OUT as it was
        figs = [
            plots.plot_pred_vs_true(y, p, os.path.join(out_dir, "pred_vs_true.png")),
            plots.plot_calibration(cnn["calibration"], os.path.join(out_dir, "calibration.png")),
            plots.plot_bland_altman(
                y, p, cnn["bland_altman"], os.path.join(out_dir, "bland_altman.png")
            ),
            plots.plot_per_bin(cnn["per_bin"], os.path.join(out_dir, "per_bin_error.png")),
            plots.plot_residual_over_time(t, y, p, seq, os.path.join(out_dir, "residual_time.png")),
        ]
        if cfg.perturb:
            figs.append(
                plots.plot_perturbations(
                    out["perturbations"],
                    os.path.join(out_dir, "perturbations.png"),
                    cnn["regression"].mae,
                )
            )
        out["table"] = _table(out)
        path = os.path.join(out_dir, "metrics.json")
        data = to_jsonable(out)
        with open(path, "w") as f:
            json.dump(data, f, indent=1, allow_nan=False)
        return EvaluationReport(path, figs, data)


@contextmanager
def _out_folder(out_dir: str) -> Iterator[None]:
    """OUT made before the work (a bad --out fails at once); one made here and left empty by
    a failed run is removed again."""
    made = not os.path.isdir(out_dir)
    try:
        os.makedirs(out_dir, exist_ok=True)
    except OSError as exc:  # a file there, or a folder that cannot be made
        raise InvalidConfig("--out", out_dir, f"a folder that can be made ({exc})") from exc
    try:
        yield
    except BaseException:
        if made and not os.listdir(out_dir):
            os.rmdir(out_dir)
        raise


def _gate(est: ForceEstimator, p, sigma, y, cfg: EvaluateConfig):
    level = est.calibrated.level if est.calibrated is not None else 0.9
    return gate_report(
        p, sigma, y, est.guardrails.sigma_gate_n, est.interval_z, level, cfg.tolerance_n
    )


def _ood(
    est: ForceEstimator, other: ForceDataset, cfg: EvaluateConfig, roi: bool
) -> dict[str, Any]:
    """The gate on every frame of another data set (out of distribution for this model)."""
    idx, images, unknown = _inputs(est, other, list(range(len(other))), roi, cfg.progress)
    p, sigma, _ = _predict(est, images, cfg.batch_size, "ood", cfg.progress)
    y = np.array([other.records[i].force_n for i in idx])
    return {
        "dataset": os.path.abspath(cfg.ood_data),
        "unknown_frames": len(unknown),
        "mae_n": float(np.mean(np.abs(p - y))) if len(y) else math.nan,
        "gate": _gate(est, p, sigma, y, cfg),
    }


def _comparators(est, ds: ForceDataset, ck, cfg: EvaluateConfig, idx, p, roi: bool):
    """The study's comparators on the same split (fitted on train/val, scored on `idx`)."""
    from perception.evaluation.comparators import run_comparators

    split = make_split(ds.records, *training_split_spec(ck))
    parts = {"train": list(split.train), "val": list(split.val), "test": idx}

    def inputs(indices):
        return ((i, im) for i, im in _iter_inputs(est, ds, indices, roi) if im is not None)

    return run_comparators(
        est, ds.records, parts, inputs, dict(zip(idx, p, strict=True)), cfg.comparator_config,
        roi, ds,
    )  # fmt: skip


def _depth_oracle(ds: ForceDataset, fit_idx: list[int], eval_idx: list[int]):
    """(the depth-oracle floor on the evaluated frames, the oracle's force on each of them
    [N], NaN without a depth), fitted on the training part (on the evaluated frames themselves
    for `--split all`); None without a depth column."""
    depth, force = ds.depths_m, ds.forces_n
    if not np.isfinite(depth[eval_idx]).any():
        return None
    fit = fit_idx if fit_idx and np.isfinite(depth[fit_idx]).sum() >= 2 else eval_idx
    estimates = oracle_estimates(depth[fit], force[fit], depth[eval_idx])
    floor = score_oracle(estimates, force[eval_idx], int(np.isfinite(depth[fit]).sum()))
    if fit is eval_idx:
        floor = floor._replace(method=floor.method.replace("the training part", "these frames"))
    return floor, estimates


def _floor_ratios(t, seq, y, p, oracle_n, seed: int):
    """The model's MAE over the depth oracle's on the frames both read, with its 1 s block and
    its whole-sequence bootstrap intervals (the cross-specimen target is a bound on this
    ratio); None when the oracle is exact there (no ratio)."""
    both = np.isfinite(oracle_n)
    oracle_err = np.abs(oracle_n[both] - y[both])
    if not oracle_err.sum() > 0:
        return None
    frames = (t[both], seq[both], np.abs(p - y)[both], oracle_err)
    return block_bootstrap_ratio(*frames, seed=seed), sequence_bootstrap_ratio(*frames, seed=seed)


def _stress(
    est: ForceEstimator, images: list[np.ndarray], y: np.ndarray, cfg: EvaluateConfig
) -> list[dict[str, Any]]:
    n = len(images) if not cfg.perturb_max_frames else min(len(images), cfg.perturb_max_frames)
    pick = np.sort(np.random.default_rng(cfg.seed).permutation(len(images))[:n])
    rows = []
    for k_i, (kind, levels) in enumerate(PERTURBATIONS.items()):
        for l_i, level in enumerate(levels):
            rng = np.random.default_rng([cfg.seed, k_i, l_i])
            pert = [perturb(images[i], kind, level, rng) for i in pick]
            p, sig, withheld = _predict(
                est, [q.image for q in pert], cfg.batch_size, f"{kind} {level:g}", cfg.progress
            )
            gate = _gate(est, p, sig, y[pick], cfg)
            reg = M.regression_metrics(y[pick], p)
            bands = M.band_metrics(y[pick], p)
            warned = M.warning_rates(y[pick], withheld)
            rows.append(
                {
                    "kind": kind,
                    "level": level,
                    "level_index": l_i,
                    "achieved_mean": float(np.mean([q.achieved for q in pert])),
                    "n": int(n),
                    "mae_n": reg.mae,
                    "rmse_n": reg.rmse,
                    "r2": reg.r2,
                    "miss_red": bands.miss_red.rate,
                    "false_red": bands.false_red.rate,
                    "withheld_fraction": float(withheld.mean()),
                    "miss_red_unwarned": warned.miss_red.rate,
                    "coverage": gate.coverage,
                    "caught_error_above_tolerance": gate.caught.rate,
                    "n_error_above_tolerance": gate.n_error_above_tolerance,
                }
            )
    return rows


def _table(out: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per estimator: the headline figures side by side."""
    rows = []
    named = [("cnn", out["cnn"]), *out.get("baselines", {}).items()]
    for name, s in named:
        r, b, ba = s["regression"], s["bands"], s["bland_altman"]
        rows.append(
            {
                "model": name,
                "mse": r.mse,
                "mae_n": r.mae,
                "rmse_n": r.rmse,
                "mdae_n": r.mdae,
                "msle": r.msle,
                "r2": r.r2,
                "median_seq_mae_n": s["median_across_sequences"]["mae_n"],
                "miss_red": b.miss_red.rate,
                "false_red": b.false_red.rate,
                "calib_slope": s["calibration"].slope,
                "ba_bias_n": ba.bias_n,
            }
        )
    return rows
