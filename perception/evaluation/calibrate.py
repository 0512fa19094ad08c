"""Fit and measure the calibrated uncertainty (perception.runtime.calibrated).

`calibrate_checkpoint` embeds the training part (principal components of the embedding) and
the validation part of a checkpoint's split, fits the cue model on half of the validation
sequences and the conformal factor on the other half, and writes a copy of the checkpoint
that carries the parameters (the estimator then reports the calibrated sigma and gates on
it). `gate_report` measures what matters on any set of estimates: the coverage of the
+- z sigma intervals, the share withheld, and the share of estimates with |error| > the
tolerance that the gate withholds (with its Wilson interval).

    python -m perception.evaluation.calibrate --model IN.pt --data DATA --out OUT.pt \\
        [--level 0.9] [--tolerance 0.5] [--cues mc_sigma_n,mahalanobis,residual]
        [--ood-false-alarm 0.01] [--test-time-mirror on|off] [--nuisance-copies]
        [--calibration-data DIR] [--json]

`--test-time-mirror` sets the written checkpoint's test-time mirror (perception.runtime.
estimator) and fits on embeddings made that way; without it the input checkpoint's is kept.
A mirrored output keeps the input's calibration without the mirror (`uncertainty_unmirrored`,
what the live loop reads: it cannot afford the mirror's second crop).

`--nuisance-copies` fits on every validation crop twice: as recorded, and with one of
training's appearance nuisances (perception.data.appearance: haze, stains, highlights,
cut-outs), so the cue model, the conformal factor and the gate see what such a nuisance does
to the error; the out-of-distribution cut stays on the clean calibration frames (the
nuisance copies would push it out). The stress perturbations are drawn by other generators
and stay unseen.

`--calibration-data DIR` adds every frame of a second recording (the same scene, regime and
frame size as DATA, a new seed) to the calibration half. Where a frame's error depends on what
its sequence drew (cross-specimen: the stiffness), the factor that covers a sequence varies a
lot between sequences, and the split's few calibration sequences fix the pooled one poorly.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Sequence
from statistics import NormalDist
from typing import Any, NamedTuple

import numpy as np

from haptics.bands import FORCE_RANGE_MAX_N
from perception.data.appearance import AppearanceConfig, randomize_appearance
from perception.errors import InvalidConfig, PerceptionError, UnknownChoice
from perception.evaluation.metrics import Proportion, wilson_interval
from perception.runtime.calibrated import CUES, CalibratedUncertainty, embedding_distances
from perception.runtime.guardrails import RED_MIN_N

__all__ = [
    "COMPONENT_FRAMES",
    "NUISANCE",
    "GateReport",
    "calibrate_checkpoint",
    "components_sample",
    "conformal_quantile",
    "fit_calibration",
    "gate_report",
    "main",
]


COMPONENT_FRAMES = 4000
"""Training embeddings the principal components are fitted on, at most: a few thousand give
stable components, and embedding all ~27 k on the int8 path took minutes."""

NUISANCE = AppearanceConfig(probability=1.0)
"""The nuisance copies' draw: one appearance nuisance on every crop, kinds uniform."""


def conformal_quantile(scores: np.ndarray, level: float) -> float:
    """The ceil((n + 1) level)-th smallest score (split-conformal), inf if n is too small."""
    s = np.sort(np.asarray(scores, np.float64))
    k = math.ceil((s.size + 1) * level)
    return float(s[k - 1]) if 1 <= k <= s.size else math.inf


def check_fit_options(
    level: float, tolerance_n: float, ood_false_alarm: float, cues: Sequence[str]
) -> None:
    """InvalidConfig / UnknownChoice for options no fit can use (checked before any work)."""
    if not 0.5 <= level < 1.0:
        raise InvalidConfig("level", level, "in [0.5, 1)")
    if not tolerance_n > 0 or not math.isfinite(tolerance_n):
        raise InvalidConfig("tolerance_n", tolerance_n, "> 0 [N]")
    if not 0.0 <= ood_false_alarm < 0.5:
        raise InvalidConfig("ood_false_alarm", ood_false_alarm, "a share in [0, 0.5)")
    bad = [c for c in cues if c not in CUES]
    if bad or not cues:
        raise UnknownChoice("cue", bad[0] if bad else "", CUES)


def fit_calibration(
    train_emb: np.ndarray,
    fit: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    cal: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    level: float = 0.9,
    tolerance_n: float = 0.5,
    components: int = 32,
    cues: Sequence[str] = CUES,
    ood_false_alarm: float = 0.01,
    catch_target: float = 0.95,
    ood_frames: int | None = None,
) -> CalibratedUncertainty:
    """Fit the cue model on `fit` = (embeddings, MC sigma [N], estimate [N], error [N]) and
    the conformal factor and gate on `cal` (same layout); principal components from
    `train_emb`. `cues` picks which cues the model may use (the others get weight 0). The gate
    withholds `catch_target` of the calibration errors above `tolerance_n` (at least). A frame
    is out of distribution beyond the Mahalanobis distance that `ood_false_alarm` of the
    calibration frames exceed (0: beyond every one), over the first `ood_frames` of them
    (None: all; the clean ones when nuisance copies follow)."""
    from scipy.optimize import nnls

    check_fit_options(level, tolerance_n, ood_false_alarm, cues)
    x = np.asarray(train_emb, np.float64)
    if x.shape[0] > COMPONENT_FRAMES:
        x = x[np.random.default_rng(0).permutation(x.shape[0])[:COMPONENT_FRAMES]]
    mean = x.mean(0)
    _, sv, vt = np.linalg.svd(x - mean, full_matrices=False)
    k = int(min(components, vt.shape[0]))
    comps, var = vt[:k], np.maximum(sv[:k] ** 2 / max(x.shape[0] - 1, 1), 1e-12)
    maha_tr, resid_tr = embedding_distances(x, mean, comps, var)
    cue_scale = np.array([1.0, np.median(maha_tr), max(np.median(resid_tr), 1e-9), 1.0])
    proto = CalibratedUncertainty(
        mean, comps, var, cue_scale, np.zeros(len(CUES)), 0.0, 1.0, level, 1.0, tolerance_n,
        math.inf, 0.0,
    )  # fmt: skip
    use = np.array([c in cues for c in CUES])
    c_fit = proto.cues(*fit[:3])
    design = np.column_stack([c_fit[:, use], np.ones(len(c_fit))])
    w, _ = nnls(design, np.abs(np.asarray(fit[3], np.float64)))
    coef = np.zeros(len(CUES))
    coef[use] = w[:-1]
    intercept = float(max(w[-1], 1e-3))
    c_cal = proto.cues(*cal[:3])
    scale_cal = np.maximum(c_cal @ coef + intercept, 1e-6)
    err_cal = np.abs(np.asarray(cal[3], np.float64))
    q = conformal_quantile(err_cal / scale_cal, level)
    if not math.isfinite(q):
        n = err_cal.size
        raise InvalidConfig("level", level, f"<= {n / (n + 1):.3f} for {n} calibration frames")
    z = NormalDist().inv_cdf(0.5 + level / 2.0)
    # out of distribution: farther (Mahalanobis) than all but `ood_false_alarm` of the held-out
    # calibration frames: a split-conformal novelty detector, which flags that share of new
    # in-distribution frames (the training frames are in-sample: the components and the network
    # were fitted on them). Measured on the rigid + appearance fine-tune, int8 path (the shares
    # of the bench scene's errors > 0.5 N withheld; chosen on the first bench set, confirmed on
    # a second one generated after): 1.25 x the farthest training frame 66 %, the farthest
    # calibration frame 85 % / 99.4 %, this cut at 1 % 98 % / 99.9 %, with 2 % of held-out
    # test frames beyond it (their frames correlate within a sequence)
    maha_cal = c_cal[:ood_frames, 1]  # None: every calibration frame
    ood = conformal_quantile(maha_cal, 1.0 - ood_false_alarm)
    if not math.isfinite(ood):
        ood = float(np.max(maha_cal))  # too few frames to certify the share: beyond every one
    # the gate: the scale that all but (1 - catch_target) of the large errors exceed
    # (conformal: the floor((n + 1)(1 - target))-th smallest of their scales), never above
    # the scale whose interval reaches the tolerance; with too few large errors to certify
    # the target (k < 1) the tolerance rule alone
    big = np.sort(scale_cal[err_cal > tolerance_n])
    k = math.floor((big.size + 1) * (1.0 - catch_target))
    by_tolerance = tolerance_n / q if q > 0 else 1e6
    gate = min(float(big[k - 1]), by_tolerance) if k >= 1 else by_tolerance
    gate = max(gate, 1e-9)
    return CalibratedUncertainty(
        mean, comps, var, cue_scale, coef, intercept, q, level, z, tolerance_n, ood, gate
    )


class GateReport(NamedTuple):
    """Coverage of the intervals and what the gate withholds, on one set of estimates."""

    n: int
    level: float
    coverage: float
    """Share with |error| <= z sigma (nominal: `level`)."""
    withheld_share: float
    """Share withheld by the guardrails (sigma gate or >= 4.5 N)."""
    n_error_above_tolerance: int
    caught: Proportion
    """Estimates with |error| > tolerance that are withheld (rate with Wilson 95 % CI)."""
    caught_by_sigma: Proportion
    """The same, counting only the sigma gate (not the >= 4.5 N rule)."""


def gate_report(
    force_n: np.ndarray,
    sigma_n: np.ndarray,
    y_true_n: np.ndarray,
    sigma_gate_n: float,
    z: float,
    level: float,
    tolerance_n: float = 0.5,
) -> GateReport:
    """Measure intervals and gate on clipped estimates [N], their sigma [N] and the truth [N]."""
    p = np.asarray(force_n, np.float64)
    s = np.asarray(sigma_n, np.float64)
    y = np.asarray(y_true_n, np.float64)
    err = np.abs(p - y)
    by_sigma = ~(s <= sigma_gate_n)  # NaN/inf sigma: withheld
    withheld = by_sigma | (p >= RED_MIN_N)
    big = err > tolerance_n
    return GateReport(
        int(p.size),
        float(level),
        float(np.mean(err <= z * s)) if p.size else math.nan,
        float(np.mean(withheld)) if p.size else math.nan,
        int(big.sum()),
        wilson_interval(int((big & withheld).sum()), int(big.sum())),
        wilson_interval(int((big & by_sigma).sum()), int(big.sum())),
    )


def _embed_part(
    est,
    ds,
    indices: Sequence[int],
    roi: bool,
    progress: bool,
    desc: str,
    nuisance_seed: int | None = None,
    sequence_prefix: str = "",
):
    """Embeddings, MC sigma [N], clipped estimates [N], truth [N] and sequence ids (after
    `sequence_prefix`) of the estimable frames; with `nuisance_seed`, of their nuisance copies
    (`NUISANCE`, drawn from that seed)."""
    from tqdm import tqdm

    from perception.evaluation.evaluate import _iter_inputs
    from perception.runtime.preprocess import preprocess_frame
    from perception.runtime.uncertainty import mc_head

    embs, ys, seqs = [], [], []
    batch: list[np.ndarray] = []
    rng = None if nuisance_seed is None else np.random.default_rng(nuisance_seed)

    def flush() -> None:
        if batch:
            embs.append(est.embed(np.stack(batch)))
            batch.clear()

    for i, im in tqdm(
        _iter_inputs(est, ds, indices, roi), total=len(indices), desc=desc, file=sys.stderr,
        disable=not progress, leave=False,
    ):  # fmt: skip
        if im is None:
            continue
        if rng is not None:
            im = randomize_appearance(im, rng, NUISANCE)
        batch.append(preprocess_frame(im, est.size_px))
        ys.append(ds.records[i].force_n)
        seqs.append(sequence_prefix + ds.records[i].sequence_id)
        if len(batch) == 32:
            flush()
    flush()
    emb = np.concatenate(embs) if embs else np.zeros((0, 1280), np.float32)
    res = mc_head(emb, est.head, est.mc_samples, est.rng, est.head_engine)
    force = np.clip(res.force_n, 0.0, FORCE_RANGE_MAX_N)  # as the guardrails clip it
    return emb, res.sigma_n, force, np.array(ys), np.array(seqs)


def components_sample(train: Sequence[int], seed: int = 0) -> list[int]:
    """The training frames (at most COMPONENT_FRAMES, seeded, in order) whose embeddings the
    principal components are fitted on."""
    pick = np.random.default_rng(seed).permutation(len(train))[:COMPONENT_FRAMES]
    return [train[k] for k in sorted(pick.tolist())]


def check_calibration_data(ds, extra) -> None:
    """InvalidConfig unless `extra` was recorded as `ds` was (scene, tissue regime, image
    size): its frames join the calibration half, so they must come from the same distribution."""
    from perception.evaluation.evaluate import dataset_regime, recorded_scene

    def kind(d) -> tuple:
        shape = d.image(0).shape if len(d) else None
        return recorded_scene(d.manifest.get("meta", {})), dataset_regime(d), shape

    def said(k: tuple) -> str:
        return f"scene {k[0] or 'not recorded'}, regime {k[1]}, frames {k[2]}"

    want, got = kind(ds), kind(extra)  # each reads a frame: once
    if got != want:
        raise InvalidConfig(
            "--calibration-data",
            f"{extra.root} ({said(got)})",
            f"a recording like --data ({said(want)})",
        )


def _fit_parts(
    model_path: str,
    data_root: str,
    seed: int,
    threads: int,
    progress: bool,
    test_time_mirror: bool | None = None,
    nuisance_copies: bool = False,
    calibration_data: str = "",
):
    """What a fit needs, on the checkpoint's own split: (checkpoint, dataset, split,
    estimator, roi, training embeddings, selection half, calibration half), each half an
    `_embed_part` result, followed by its nuisance copies with `nuisance_copies`. The halves
    are those training cut (validation_halves): the calibration half took no part in model
    selection, so factors fitted there hold on the test part. `calibration_data` (a second
    recording, every sequence new) adds all its frames to the calibration half: the factors
    vary by sequence, so more sequences pin them down. `test_time_mirror` (None: the
    checkpoint's) sets how the frames are embedded."""
    import dataclasses

    from perception.data.dataset import load_dataset
    from perception.data.splits import make_split, validation_halves
    from perception.evaluation.evaluate import training_split_spec
    from perception.model.checkpoint import load_checkpoint
    from perception.runtime.estimator import ForceEstimator

    ck = load_checkpoint(model_path)
    if test_time_mirror is not None:  # the fit reads no earlier calibration
        ck = dataclasses.replace(
            ck, test_time_mirror=test_time_mirror, uncertainty={}, uncertainty_unmirrored={}
        )
    ds = load_dataset(data_root)
    extra = load_dataset(calibration_data) if calibration_data else None
    if extra is not None:
        check_calibration_data(ds, extra)
    split = make_split(ds.records, *training_split_spec(ck))
    sel_idx, cal_idx = validation_halves(
        ds.records, list(split.val), int(ck.training.get("config", {}).get("seed", 0))
    )
    est = ForceEstimator(ck, "auto", seed=seed, threads=threads)
    roi = ck.roi_half_width_m > 0
    train_emb = _embed_part(est, ds, components_sample(split.train), roi, progress, "train")[0]
    sel = _embed_part(est, ds, sel_idx, roi, progress, "val (selection half)")
    cal_parts = [(ds, cal_idx, "val (calibration half)", "")]
    if extra is not None:  # its sequence ids would repeat the split's: named after its folder
        name = os.path.basename(os.path.normpath(calibration_data)) + "/"
        cal_parts.append((extra, list(range(len(extra))), "calibration data", name))
    held = _union(*(_embed_part(est, d, i, roi, progress, desc, None, pre)
                    for d, i, desc, pre in cal_parts))  # fmt: skip
    if nuisance_copies:  # the copies follow every clean row
        sel = _union(sel, _embed_part(est, ds, sel_idx, roi, progress, "nuisance", seed + 1))
        held = _union(
            held,
            *(_embed_part(est, d, i, roi, progress, "nuisance", seed + 2 + k, pre)
              for k, (d, i, _, pre) in enumerate(cal_parts)),
        )  # fmt: skip
    return ck, ds, split, est, roi, train_emb, sel, held


def _union(*parts):
    """`_embed_part` results' rows one after the other, array by array."""
    return tuple(np.concatenate(arrays) for arrays in zip(*parts, strict=True))


def _cue_part(part):
    """(embeddings, MC sigma, estimate, error) of an `_embed_part` result [N]."""
    emb, sigma, force, truth = part[:4]
    return emb, sigma, force, force - truth


def calibrate_checkpoint(
    model_path: str,
    data_root: str,
    out_path: str,
    level: float = 0.9,
    tolerance_n: float = 0.5,
    cues: Sequence[str] = CUES,
    seed: int = 0,
    threads: int = 1,
    progress: bool = True,
    ood_false_alarm: float = 0.01,
    test_time_mirror: bool | None = None,
    nuisance_copies: bool = False,
    calibration_data: str = "",
) -> dict[str, Any]:
    """Fit on the checkpoint's own training part and the validation halves its training cut
    (`_fit_parts`, with their nuisance copies if asked, and `calibration_data`'s frames in the
    calibration half); write OUT with the parameters (and `test_time_mirror`, None: the input
    checkpoint's); return the figures."""
    import torch

    from perception.model.checkpoint import check_checkpoint_path

    check_checkpoint_path(out_path)  # before any embedding
    ck, *_, train_emb, sel, held = _fit_parts(
        model_path, data_root, seed, threads, progress, test_time_mirror, nuisance_copies,
        calibration_data,
    )  # fmt: skip
    clean_held = len(held[0]) // 2 if nuisance_copies else None  # the copies follow the clean
    cal = fit_calibration(
        train_emb, _cue_part(sel), _cue_part(held), level, tolerance_n, cues=cues,
        ood_false_alarm=ood_false_alarm, ood_frames=clean_held,
    )  # fmt: skip
    payload = torch.load(model_path, map_location="cpu", weights_only=True)
    was_mirrored = payload.get("test_time_mirror", False)
    unmirrored = payload.get("uncertainty_unmirrored" if was_mirrored else "uncertainty")
    payload["uncertainty"] = {**cal.to_payload(), "nuisance_copies": nuisance_copies}
    payload["test_time_mirror"] = ck.test_time_mirror
    payload.pop("uncertainty_unmirrored", None)
    if ck.test_time_mirror and unmirrored:  # the input's reading without the mirror stays
        payload["uncertainty_unmirrored"] = unmirrored
    tmp = out_path + ".tmp"
    torch.save(payload, tmp)
    os.replace(tmp, out_path)
    return {
        "checkpoint": out_path,
        "cues": list(cues),
        "coef": cal.coef.tolist(),
        "intercept_n": cal.intercept_n,
        "q": cal.q,
        "sigma_gate_n": cal.sigma_gate_n,
        "gate_scale_n": cal.gate_scale_n,
        "gate_basis": "catch_target"
        if cal.gate_scale_n < cal.tolerance_n / cal.q - 1e-12
        else "tolerance (too few large errors to certify the catch target, or it is looser)",
        "ood_distance": cal.ood_distance,
        "ood_false_alarm": ood_false_alarm,
        "test_time_mirror": ck.test_time_mirror,
        "nuisance_copies": nuisance_copies,
        "calibration_data": calibration_data,
        "val_frames_fit": int(sel[0].shape[0]),
        "val_frames_calibrate": int(held[0].shape[0]),
        "calibration_sequences": sorted(set(held[4].tolist())),
    }


METHODS: dict[str, tuple[str, ...]] = {
    "mc_conformal": ("mc_sigma_n",),
    "distance_conformal": ("mahalanobis", "residual"),
    "force_conformal": ("force_n",),
    "embedding_conformal": ("mc_sigma_n", "mahalanobis", "residual"),
    "combined_conformal": CUES,
}
"""The calibrated variants `compare_methods` measures beside the uncalibrated MC-dropout gate."""


def compare_methods(
    model_path: str,
    data_root: str,
    level: float = 0.9,
    tolerance_n: float = 0.5,
    seed: int = 0,
    threads: int = 1,
    perturb_frames: int = 300,
    ood_data: str = "",
    progress: bool = True,
) -> dict[str, Any]:
    """Measure each uncertainty method on the held-out (test) sequences, the stress
    perturbations at their middle level and (optionally) another data set's frames.

    Every method is fitted on the same train/val parts; `mc_p95` is the raw MC-dropout
    sigma gated at its validation 95th percentile (the earlier runtime's rule).
    """
    from perception.data.dataset import load_dataset
    from perception.data.perturb import PERTURBATIONS, perturb
    from perception.runtime.preprocess import preprocess_frame
    from perception.runtime.uncertainty import mc_head

    other = load_dataset(ood_data) if ood_data else None  # used last: read before the fit
    ck, ds, split, est, roi, train_emb, sel, held = _fit_parts(
        model_path, data_root, seed, threads, progress
    )
    sel, held = _cue_part(sel), _cue_part(held)
    test = _embed_part(est, ds, list(split.test), roi, progress, "test")

    # stressed test frames: every perturbation at its middle level on a seeded subset
    from perception.evaluation.evaluate import _iter_inputs

    rng = np.random.default_rng(seed)
    pick = sorted(rng.permutation(len(split.test))[:perturb_frames].tolist())
    base = [(i, im) for i, im in _iter_inputs(est, ds, [split.test[k] for k in pick], roi)]
    base = [(i, im) for i, im in base if im is not None]
    stressed = []
    for k_i, (kind, levels) in enumerate(PERTURBATIONS.items()):
        prng = np.random.default_rng([seed, k_i, 1])
        imgs = [perturb(im, kind, levels[1], prng).image for _, im in base]
        emb = np.concatenate(
            [
                est.embed(np.stack([preprocess_frame(x, est.size_px) for x in imgs[j : j + 32]]))
                for j in range(0, len(imgs), 32)
            ]
        )
        y = np.array([ds.records[i].force_n for i, _ in base])
        stressed.append((kind, emb, y))
    sets = {"held_out": test[:4]}
    for kind, emb, y in stressed:
        res = mc_head(emb, est.head, est.mc_samples, est.rng, est.head_engine)
        sets[f"stress_{kind}"] = (emb, res.sigma_n, np.clip(res.force_n, 0, 5), y)
    if other is not None:
        sets["ood"] = _embed_part(est, other, list(range(len(other))), roi, progress, "ood")[:4]
    z90 = NormalDist().inv_cdf(0.5 + level / 2.0)
    out: dict[str, Any] = {"level": level, "tolerance_n": tolerance_n, "methods": {}}
    p95 = ck.sigma_p95_n
    out["methods"]["mc_p95"] = {
        k: gate_report(v[2], v[1], v[3], p95, z90, level, tolerance_n) for k, v in sets.items()
    }
    for name, cues in METHODS.items():
        cal = fit_calibration(train_emb, sel, held, level, tolerance_n, cues=cues)
        out["methods"][name] = {
            k: gate_report(
                v[2], cal.sigma_n(*v[:3]), v[3], cal.sigma_gate_n, cal.z, level, tolerance_n
            )
            for k, v in sets.items()
        }
        out["methods"][name]["params"] = {"coef": cal.coef.tolist(), "q": cal.q,
                                          "sigma_gate_n": cal.sigma_gate_n}  # fmt: skip
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """The command line; a user error (a missing file, a bad option) is one line, exit 2."""
    try:
        return _main(argv)
    except PerceptionError as exc:
        print(f"calibrate: {exc}", file=sys.stderr)
        return 2


def _main(argv: Sequence[str] | None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", required=True)
    parser.add_argument("--data", required=True)
    parser.add_argument("--out", required=True)
    parser.add_argument("--level", type=float, default=0.9)
    parser.add_argument("--tolerance", type=float, default=0.5, help="gate tolerance [N]")
    parser.add_argument("--cues", default=",".join(CUES))
    parser.add_argument(
        "--ood-false-alarm",
        type=float,
        default=0.01,
        help="share of calibration frames beyond the out-of-distribution cut (0: none)",
    )
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument(
        "--nuisance-copies",
        action="store_true",
        help="also fit on a copy of every validation crop with one training appearance "
        "nuisance (haze, stains, highlights, cut-outs)",
    )
    parser.add_argument(
        "--calibration-data",
        default="",
        help="a second recording (same scene, regime and frame size; no sequence of it trained "
        "on or tested) whose frames join the calibration half",
    )
    parser.add_argument(
        "--test-time-mirror",
        choices=("on", "off"),
        help="average each crop with its left-right mirror (default: the checkpoint's)",
    )
    parser.add_argument(
        "--compare",
        action="store_true",
        help="measure every method (held-out, stress, --ood-data) and write that report (JSON) "
        "to --out instead of a checkpoint",
    )
    parser.add_argument("--ood-data", default="")
    parser.add_argument("--perturb-frames", type=int, default=300)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    if args.threads < 0:
        raise InvalidConfig("--threads", args.threads, "an integer >= 0 (0: every core)")
    if args.perturb_frames < 1:
        raise InvalidConfig("--perturb-frames", args.perturb_frames, "an integer >= 1")
    cues = tuple(c for c in args.cues.split(",") if c)
    check_fit_options(args.level, args.tolerance, args.ood_false_alarm, cues)  # before any work
    if args.compare and args.calibration_data:
        raise InvalidConfig("--calibration-data", args.calibration_data, "a fit's, not --compare's")
    if args.compare:
        from perception.evaluation.evaluate import to_jsonable

        res = compare_methods(
            args.model, args.data, args.level, args.tolerance, threads=args.threads,
            perturb_frames=args.perturb_frames, ood_data=args.ood_data, progress=not args.json,
        )  # fmt: skip
        with open(args.out, "w") as f:
            json.dump(to_jsonable(res), f, indent=1)
        print(json.dumps(to_jsonable(res)) if args.json else f"written {args.out}")
        return 0
    res = calibrate_checkpoint(
        args.model,
        args.data,
        args.out,
        args.level,
        args.tolerance,
        cues,
        threads=args.threads,
        progress=not args.json,
        ood_false_alarm=args.ood_false_alarm,
        test_time_mirror=None if args.test_time_mirror is None else args.test_time_mirror == "on",
        nuisance_copies=args.nuisance_copies,
        calibration_data=args.calibration_data,
    )
    print(json.dumps(res) if args.json else "\n".join(f"{k}: {v}" for k, v in res.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
