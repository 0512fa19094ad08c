"""Score the comparators beside the CNN on the same split (see the package docstring).

Every comparator sees what the CNN sees (whole frames, or the runtime's ROI crops for a ROI
model; frames whose tip is Unknown are skipped by all), is fitted on the training part
(penalty / early stopping on the validation part) and scored on the evaluated part. Figures
per model: median MAE / RMSE across sequences (the study's headline), overall MAE, 1 s
block-bootstrap CIs, per-sequence MAE, and the paired Wilcoxon test of per-sequence MAE
against the CNN. The ridge comparators are deterministic (one fit); TCN-5 runs `seeds` seeds
(its per-sequence MAE is averaged over them for the test, and each seed's median is listed).
OF-2 is a trained checkpoint (`of2_model`), scored once, beside its control (`of2_control`)
when one is given: the Wilcoxon against the control is the flow channel's own effect.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from haptics.bands import FORCE_RANGE_MAX_N
from perception.data.dataset import ForceDataset
from perception.errors import InvalidConfig, UnknownChoice
from perception.evaluation import metrics as M
from perception.evaluation.bootstrap import block_bootstrap_ci
from perception.evaluation.comparators.contour import contour_features
from perception.evaluation.comparators.flow import flow_features
from perception.evaluation.comparators.of2 import predict_checkpoint_n
from perception.evaluation.comparators.ridge import fit_ridge_on_val
from perception.evaluation.comparators.tcn import causal_windows, train_tcn5
from perception.evaluation.compare import paired_wilcoxon
from perception.runtime.preprocess import preprocess_frame

__all__ = ["COMPARATORS", "TRAINED_HERE", "ComparatorConfig", "run_comparators"]

TRAINED_HERE = ("flow_ridge", "contour_ridge", "tcn5")
"""The comparators fitted in the evaluation itself (what `--comparators all` runs without an
OF-2 checkpoint)."""
COMPARATORS = (*TRAINED_HERE, "of2")


@dataclass(frozen=True)
class ComparatorConfig:
    """Which comparators, TCN-5 seeds, feature size [px], TCN epochs, bootstrap seed, and the
    OF-2 checkpoint with its control (perception.evaluation.comparators.of2)."""

    which: tuple[str, ...] = TRAINED_HERE
    seeds: int = 5
    feature_size_px: int = 128
    tcn_epochs: int = 100
    seed: int = 0
    progress: bool = True
    of2_model: str = ""
    of2_control: str = ""

    def __post_init__(self) -> None:
        bad = [w for w in self.which if w not in COMPARATORS]
        if bad:
            raise UnknownChoice("comparator", bad[0], COMPARATORS)
        if self.seeds < 1 or self.tcn_epochs < 1:
            raise InvalidConfig("seeds/tcn_epochs", (self.seeds, self.tcn_epochs), ">= 1 each")
        if ("of2" in self.which) != bool(self.of2_model):
            raise InvalidConfig(
                "of2_model", self.of2_model, "a `silsim train --flow-channel` checkpoint, given "
                "with the of2 comparator (--comparators of2 --of2-model CKPT) and only with it",
            )  # fmt: skip
        if self.of2_control and not self.of2_model:
            raise InvalidConfig("of2_control", self.of2_control, "'' without an of2_model")


def _time_order(records, indices: Sequence[int]) -> dict[str, list[int]]:
    """Indices by track (a sequence, or one instrument of it), each in time order: flow and
    TCN-5 windows follow one instrument's crops, never alternate between two."""
    by_seq: dict[str, list[int]] = {}
    for i in indices:
        by_seq.setdefault(records[i].track_id, []).append(i)
    return {s: sorted(v, key=lambda i: records[i].t_s) for s, v in by_seq.items()}


def _features(est, records, order, inputs: Callable, cfg: ComparatorConfig, roi: bool):
    """Flow, contour features and embeddings of every frame, one sequence at a time."""
    from tqdm import tqdm

    flow, contour, emb = {}, {}, {}
    need_emb = "tcn5" in cfg.which
    for seq in tqdm(order, desc="comparator features", file=sys.stderr, disable=not cfg.progress):
        idx = order[seq]
        images = [im for _, im in inputs(idx)]
        t = [records[i].t_s for i in idx]
        if "flow_ridge" in cfg.which:
            for i, f in zip(idx, flow_features(images, t, cfg.feature_size_px), strict=True):
                flow[i] = f
        for i, im in zip(idx, images, strict=True):
            r = records[i]
            tip = None if roi else (r.tip_u_px, r.tip_v_px)  # a ROI crop is centred on the tip
            if "contour_ridge" in cfg.which:
                contour[i] = contour_features(im, tip, cfg.feature_size_px)
        if need_emb:
            for a in range(0, len(idx), 32):
                x = np.stack([preprocess_frame(im, est.size_px) for im in images[a : a + 32]])
                for i, e in zip(idx[a : a + 32], est.embed(x), strict=True):
                    emb[i] = e
    return flow, contour, emb


def _score(t, seq, y, p, seed: int) -> dict[str, Any]:
    per = M.per_sequence_metrics(y, p, seq)
    return {
        "median_seq_mae_n": float(np.median([r.mae for r in per.values()])),
        "median_seq_rmse_n": float(np.median([r.rmse for r in per.values()])),
        "mae_n": float(np.mean(np.abs(p - y))),
        "ci95": block_bootstrap_ci(t, seq, y, p, seed=seed),
        "per_sequence_mae_n": {s: r.mae for s, r in per.items()},
    }


def run_comparators(
    est,
    records,
    parts: Mapping[str, Sequence[int]],
    inputs: Callable[[Sequence[int]], Iterator[tuple[int, np.ndarray]]],
    cnn_pred_n: Mapping[int, float],
    config: ComparatorConfig | None = None,
    roi: bool = False,
    dataset: ForceDataset | None = None,
) -> dict[str, Any]:
    """Fit on parts["train"] (+ "val"), score on parts["test"] beside the CNN's predictions.

    `inputs(indices)` yields (index, network input) for estimable frames only; `cnn_pred_n`
    maps each scored index to the CNN's clipped estimate [N]; `dataset` (the records' own)
    is read by OF-2, which cuts its crops and flow itself.
    """
    cfg = config or ComparatorConfig()
    fitted_here = [w for w in cfg.which if w in TRAINED_HERE]
    est_parts = {}
    order_all: dict[str, list[int]] = {}
    for name in ("train", "val", "test"):
        if name != "test" and not fitted_here:  # OF-2 alone: trained already, nothing to fit
            est_parts[name] = []
            continue
        kept = [i for i, _ in inputs(parts[name])] if name != "test" else list(cnn_pred_n)
        est_parts[name] = kept
        for s, v in _time_order(records, kept).items():
            order_all.setdefault(s, []).extend(v)
    order = {s: sorted(v, key=lambda i: records[i].t_s) for s, v in order_all.items()}
    flow, contour, emb = (
        _features(est, records, order, inputs, cfg, roi) if fitted_here else ({},) * 3
    )
    test = est_parts["test"]
    y = {i: records[i].force_n for v in order.values() for i in v}
    yt = np.array([y[i] for i in test])
    tt = np.array([records[i].t_s for i in test])
    st = np.array([records[i].sequence_id for i in test])
    cnn = np.array([cnn_pred_n[i] for i in test])
    out: dict[str, Any] = {"cnn": _score(tt, st, yt, cnn, cfg.seed), "n_frames": len(test)}
    for name, feats in (("flow_ridge", flow), ("contour_ridge", contour)):
        if name not in cfg.which:
            continue

        def stack(idx, feats=feats):
            return np.stack([feats[i] for i in idx])

        model = fit_ridge_on_val(
            stack(est_parts["train"]),
            np.array([y[i] for i in est_parts["train"]]),
            stack(est_parts["val"]),
            np.array([y[i] for i in est_parts["val"]]),
        )
        p = np.clip(model.predict(stack(test)), 0.0, FORCE_RANGE_MAX_N)
        out[name] = {**_score(tt, st, yt, p, cfg.seed), "alpha": model.alpha, "seeds": 1}
    if "tcn5" in cfg.which:
        windows = causal_windows(order)
        runs = []
        for s in range(cfg.seeds):
            p, n_ep = train_tcn5(
                emb, windows, y, est_parts["train"], est_parts["val"], test, seed=s,
                epochs=cfg.tcn_epochs,
            )  # fmt: skip
            runs.append((_score(tt, st, yt, np.clip(p, 0.0, FORCE_RANGE_MAX_N), cfg.seed), n_ep))
        first = runs[0][0]
        mean_seq = {
            k: float(np.mean([r["per_sequence_mae_n"][k] for r, _ in runs]))
            for k in first["per_sequence_mae_n"]
        }
        out["tcn5"] = {
            **first,
            "median_seq_mae_n": float(np.median([r["median_seq_mae_n"] for r, _ in runs])),
            "median_seq_rmse_n": float(np.median([r["median_seq_rmse_n"] for r, _ in runs])),
            "mae_n": float(np.median([r["mae_n"] for r, _ in runs])),
            "median_seq_mae_n_by_seed": [r["median_seq_mae_n"] for r, _ in runs],
            "epochs_by_seed": [n for _, n in runs],
            "per_sequence_mae_n": mean_seq,
            "seeds": cfg.seeds,
            "ci95_note": "ci95 of seed 0; medians over seeds",
        }
    rows = list(cfg.which)
    if "of2" in cfg.which:
        if dataset is None:
            raise InvalidConfig("dataset", None, "the ForceDataset of `records` (OF-2 reads it)")
        arms = {"of2": cfg.of2_model, "of2_control": cfg.of2_control}
        for name, path in arms.items():
            if path:
                p = predict_checkpoint_n(path, dataset, test)
                out[name] = {**_score(tt, st, yt, p, cfg.seed), "checkpoint": path, "seeds": 1}
        if cfg.of2_control:
            rows.append("of2_control")
            out["of2"]["wilcoxon_vs_control"] = paired_wilcoxon(
                out["of2_control"]["per_sequence_mae_n"], out["of2"]["per_sequence_mae_n"]
            )
    cnn_seq = out["cnn"]["per_sequence_mae_n"]
    for name in rows:
        out[name]["wilcoxon_vs_cnn"] = paired_wilcoxon(cnn_seq, out[name]["per_sequence_mae_n"])
    out["table"] = [
        {
            "model": name,
            "median_seq_mae_n": out[name]["median_seq_mae_n"],
            "median_seq_rmse_n": out[name]["median_seq_rmse_n"],
            "mae_n": out[name]["mae_n"],
            "mae_ci95_n": [out[name]["ci95"]["mae_n"].low, out[name]["ci95"]["mae_n"].high],
            "wilcoxon_p": None if name == "cnn" else out[name]["wilcoxon_vs_cnn"].p_value,
            "effect_r": None if name == "cnn" else out[name]["wilcoxon_vs_cnn"].effect_r,
            "seeds": out[name].get("seeds", 1),
        }
        for name in ("cnn", *rows)
    ]
    return out
