"""Evaluation of a checkpoint on a dataset part: metrics.json, PNG plots, baselines, stress tests.

The part (default `test`) is rebuilt from the split recorded in the checkpoint (kind, seed), so
the held-out sequences are exactly those never trained on; `all` evaluates every frame (a
separate held-out dataset). Estimates are the runtime's: preprocess, backbone, MC head,
clipped to [0, 5] N; metrics use that number even when the gate withholds it (the withheld
fraction is reported beside). Baselines are fitted on the training part of the same split.
"""

from __future__ import annotations

import json
import math
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from haptics.bands import FORCE_RANGE_MAX_N, GREEN_MAX_N, RED_MIN_N
from perception.data.dataset import ForceDataset, load_dataset
from perception.data.perturb import PERTURBATIONS, perturb
from perception.data.splits import make_split
from perception.errors import InvalidConfig, SplitError
from perception.evaluation import metrics as M
from perception.evaluation.baselines import BASELINES, fit_baseline, image_features
from perception.model.checkpoint import load_checkpoint
from perception.runtime.estimator import ForceEstimator
from perception.runtime.guardrails import apply_guardrails
from perception.runtime.preprocess import preprocess_frame

__all__ = ["PARTS", "EvaluateConfig", "EvaluationReport", "evaluate", "summarise", "to_jsonable"]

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
    progress: bool = True
    threads: int = 0  # 0: every core

    def __post_init__(self) -> None:
        if self.part not in PARTS:
            raise InvalidConfig("split", self.part, f"one of {', '.join(PARTS)}")
        if self.batch_size < 1 or self.perturb_max_frames < 0:
            raise InvalidConfig(
                "batch_size/perturb_max_frames",
                (self.batch_size, self.perturb_max_frames),
                ">= 1 / >= 0",
            )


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


def summarise(t_s: np.ndarray, y: np.ndarray, p: np.ndarray, seq: np.ndarray) -> dict[str, Any]:
    """Every metric of the paper for one estimator on one part."""
    per_seq = M.per_sequence_metrics(y, p, seq)
    xcorr = {}
    for s in per_seq:
        m = seq == s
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
            f"{thr:.1f}": M.crossing_lags(t_s, y, p, seq, thr) for thr in (GREEN_MAX_N, RED_MIN_N)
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
            "per_sequence": xcorr,
        },
        "per_bin": M.per_bin_errors(y, p),
        "per_sequence": per_seq,
    }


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
    return np.array(forces), np.array(sigmas), np.array(withheld, bool)


def _part_indices(ds: ForceDataset, ck, part: str) -> tuple[list[int], list[int], dict]:
    if part == "all":
        return list(range(len(ds))), [], {"part": "all"}
    sp = ck.training.get("split", {})
    kind, seed = sp.get("kind", "sequence"), int(sp.get("seed", 0))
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
    idx, train_idx, split_info = _part_indices(ds, ck, cfg.part)
    est = ForceEstimator(ck, cfg.backend, seed=cfg.seed, threads=cfg.threads)
    os.makedirs(out_dir, exist_ok=True)
    images = [ds.image(i) for i in _progress(idx, len(idx), "read", cfg.progress)]
    rec = [ds.records[i] for i in idx]
    y = np.array([r.force_n for r in rec])
    t = np.array([r.t_s for r in rec])
    seq = np.array([r.sequence_id for r in rec])
    p, sigma, withheld = _predict(est, images, cfg.batch_size, "estimate", cfg.progress)
    cnn = summarise(t, y, p, seq)
    out: dict[str, Any] = {
        "checkpoint": os.path.abspath(checkpoint_path),
        "dataset": os.path.abspath(data_root),
        "split": split_info,
        "n_frames": len(idx),
        "backend": est.backend,
        "input_size_px": ck.input_size_px,
        "sigma_gate_n": ck.sigma_p95_n,
        "withheld_fraction": float(withheld.mean()),
        "sigma_median_n": float(np.median(sigma)),
        "cnn": cnn,
    }
    if cfg.baselines and train_idx:
        size = cfg.baseline_size_px
        f_train = np.array(
            [
                image_features(ds.image(i), size)
                for i in _progress(train_idx, len(train_idx), "baseline features", cfg.progress)
            ]
        )
        f_eval = np.array([image_features(im, size) for im in images])
        y_train = np.array([ds.records[i].force_n for i in train_idx])
        out["baselines"] = {}
        for name, degree in BASELINES.items():
            model = fit_baseline(f_train, y_train, degree)
            pb = np.clip(model.predict(f_eval), 0.0, FORCE_RANGE_MAX_N)
            out["baselines"][name] = summarise(t, y, pb, seq)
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
        rows = _stress(est, images, y, cfg)
        out["perturbations"] = rows
        figs.append(
            plots.plot_perturbations(
                rows, os.path.join(out_dir, "perturbations.png"), cnn["regression"].mae
            )
        )
    out["table"] = _table(out)
    path = os.path.join(out_dir, "metrics.json")
    data = to_jsonable(out)
    with open(path, "w") as f:
        json.dump(data, f, indent=1, allow_nan=False)
    return EvaluationReport(path, figs, data)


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
            p, _, withheld = _predict(
                est, [q.image for q in pert], cfg.batch_size, f"{kind} {level:g}", cfg.progress
            )
            reg = M.regression_metrics(y[pick], p)
            bands = M.band_metrics(y[pick], p)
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
