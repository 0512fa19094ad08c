"""Write the shipped model's card from measured files only (no figure typed by hand).

    python -m perception.evaluation.model_card --checkpoint CKPT --metrics EVAL/metrics.json \
        [--transfer EVAL2/metrics.json] [--bench bench.json] [--floor floor.json] \
        [--notes NOTES.md] --commands reproduce.sh --out CARD.md
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

from haptics.bands import FORCE_RANGE_MAX_N, RED_MIN_N
from perception.runtime.calibrated import CUES, CalibratedUncertainty

__all__ = ["main", "model_card"]

TARGETS = {
    "mae_n": ("<=", 0.10),
    "r2": (">=", 0.98),
    "miss_red": ("<=", 0.0),
    "false_red": ("<=", 0.02),
}


def _f(x: Any, digits: int = 3) -> str:
    return "n/a" if x is None else f"{x:.{digits}f}"


def _ok(value: float | None, kind: str, limit: float) -> str:
    if value is None:
        return "n/a"
    return "met" if (value <= limit if kind == "<=" else value >= limit) else "**not met**"


def _rate(r: dict) -> str:
    if r.get("rate") is None:
        return "n/a (no frames)"
    return (
        f"{100 * r['rate']:.1f} % ({r['k']}/{r['n']}; 95 % CI {100 * r['ci_low']:.1f}-"
        f"{100 * r['ci_high']:.1f} %)"
    )


def _summary_rows(m: dict) -> list[str]:
    cnn = m["cnn"]
    reg, bands = cnn["regression"], cnn["bands"]
    values = {
        "mae_n": reg["mae"],
        "r2": reg["r2"],
        "miss_red": bands["miss_red"]["rate"],
        "false_red": bands["false_red"]["rate"],
    }
    rows = ["| figure | measured | target | |", "|---|---|---|---|"]
    for key, (kind, limit) in TARGETS.items():
        rows.append(
            f"| {key} | {_f(values[key], 4)} | {kind} {limit} | {_ok(values[key], kind, limit)} |"
        )
    return rows


def _gate_text(ck: dict) -> str:
    """The sigma gate the estimator applies, and where it comes from."""
    if ck.get("uncertainty"):
        cal = CalibratedUncertainty.from_payload(ck["uncertainty"])
        return (
            f"{cal.sigma_gate_n:.3f} N (the calibrated gate, set on held-out calibration "
            f"sequences to withhold the estimates likely to be wrong by more than "
            f"{cal.tolerance_n:g} N; perception/runtime/calibrated.py)"
        )
    return f"{ck['sigma_p95_n']:.3f} N (the validation 95th percentile)"


def _metrics_section(m: dict) -> list[str]:
    cnn = m["cnn"]
    reg, bands, cal, ba, xc = (
        cnn[k] for k in ("regression", "bands", "calibration", "bland_altman", "cross_correlation")
    )
    med = cnn["median_across_sequences"]
    lines = [
        f"{m['n_frames']} frames of the `{m['split']['part']}` part "
        f"({m['split']['kind']} split, seed {m['split']['seed']}; matches the training "
        f"split: {m['split']['matches_training_split']}), backend {m['backend']}; "
        f"{100 * m['withheld_fraction']:.1f} % of frames withheld as High/Unknown "
        f"(sigma gate {m['sigma_gate_n']:.3f} N).",
        "",
        *_summary_rows(m),
        "",
        "| MSE [N^2] | MAE [N] | RMSE [N] | MdAE [N] | MSLE | R2 | median MAE across "
        "sequences [N] |",
        "|---|---|---|---|---|---|---|",
        f"| {_f(reg['mse'], 4)} | {_f(reg['mae'], 4)} | {_f(reg['rmse'], 4)} | "
        f"{_f(reg['mdae'], 4)} | {_f(reg['msle'], 4)} | {_f(reg['r2'], 4)} | "
        f"{_f(med['mae_n'], 4)} ({med['n_sequences']} sequences) |",
        "",
        f"- Band confusion (rows true Green/Yellow/Red, columns predicted): "
        f"`{bands['confusion']}`; Miss-Red {_rate(bands['miss_red'])}; "
        f"False-Red {_rate(bands['false_red'])} (Wilson intervals).",
        *_warning_line(m.get("warning_bands")),
        f"- Calibration by deciles: slope {_f(cal['slope'])}, intercept "
        f"{_f(cal['intercept_n'])} N.",
        f"- Bland-Altman: bias {_f(ba['bias_n'])} N, limits of agreement "
        f"[{_f(ba['loa_low_n'])}, {_f(ba['loa_high_n'])}] N, proportional-bias slope "
        f"{_f(ba['prop_slope'])}.",
        f"- Cross-correlation: median peak r {_f(xc['median_peak_r'])} at lag "
        f"{_f(xc['median_lag_s'])} s.",
    ]
    for thr, c in cnn["crossing_lag"].items():
        lines.append(
            f"- Threshold crossing at {thr} N: median lag {_f(c.get('median_lag_s'))} s "
            f"over {c['n_sequences_crossing']} crossing sequences, {c['n_missed']} "
            f"missed, {c['n_spurious']} spurious."
        )
    bins = [b for b in cnn["per_bin"] if b["n"]]
    signed = all("bias_n" in b for b in bins)  # files written before the bias have none
    note = "; bias: mean of estimate - truth" if signed else ""
    lines += [
        "",
        f"Per-bin error (true force bins{note}):",
        "",
        "| bin [N] | frames | MAE [N] | RMSE [N] |" + (" bias [N] |" if signed else ""),
        "|---|---|---|---|" + ("---|" if signed else ""),
    ]
    lines += [
        f"| {b['lo_n']:.1f}-{b['hi_n']:.1f} | {b['n']} | {_f(b['mae_n'])} | {_f(b['rmse_n'])} |"
        + (f" {b['bias_n']:+.3f} |" if signed else "")
        for b in bins
    ]
    lines += [
        "",
        "Baselines on the same frames (fitted on the training part):",
        "",
        "| model | MAE [N] | RMSE [N] | R2 | Miss-Red | False-Red |",
        "|---|---|---|---|---|---|",
    ]
    for name, b in [("cnn", cnn), *m.get("baselines", {}).items()]:
        r = b["regression"]
        lines.append(
            f"| {name} | {_f(r['mae'])} | {_f(r['rmse'])} | {_f(r['r2'])} | "
            f"{_f(b['bands']['miss_red']['rate'])} | "
            f"{_f(b['bands']['false_red']['rate'])} |"
        )
    return lines


def _perturb_section(m: dict) -> list[str]:
    rows = m.get("perturbations", [])
    if not rows:
        return ["Not run (evaluate without --perturb)."]
    out = [
        "| perturbation | level | achieved | frames | MAE [N] | middle level <= 0.30 N |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        middle = _ok(r["mae_n"], "<=", 0.30) if r["level_index"] == 1 else ""
        out.append(
            f"| {r['kind']} | {r['level']} | {_f(r.get('achieved_mean'))} | {r['n']} | "
            f"{_f(r['mae_n'])} | {middle} |"
        )
    return out


def _two_tips_text(row: dict) -> str:
    """Both instruments' median / p95 [ms] (benches from before it was measured: a dash)."""
    med, p95 = row.get("two_tips_median_ms", math.nan), row.get("two_tips_p95_ms", math.nan)
    return "–" if math.isnan(med) else f"{med:.1f} / {p95:.1f}"


def _bench_section(bench: dict) -> list[str]:
    out = [
        f"Batch 1, {bench['repeats']} calls per case, camera frame {bench['frame_px']} px, "
        f"model: {Path(str(bench['model'])).name} at its size, random weights elsewhere.",
        "",
        "| input [px] | backend | threads | median [ms] | p95 [ms] | network [ms] | "
        "head (dropout draws) [ms] | two tips median / p95 [ms] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    out += [
        f"| {r['size_px']} | {r['backend']} | {r['threads']} | {r['median_ms']:.1f} | "
        f"{r['p95_ms']:.1f} | {r['network_ms']:.1f} | {r['head_mc_ms']:.1f} "
        f"({r['mc_samples']}) | {_two_tips_text(r)} |"
        for r in bench["results"]
    ]
    return out


def _data_section(tr: dict, meta: dict) -> str:
    frames = ", ".join(f"{k} {v}" for k, v in tr["frames"].items())
    common = (
        f"Frames: {frames}; test sequences {tr['split']['test_sequences']}. Protocol: "
        f"`{json.dumps(meta['protocol'])}`."
    )
    if meta.get("scene") == "robot":
        return (
            f"`silsim dataset --scene robot` (seed {meta['seed']}, {meta['sequences']} "
            f"sequences, regime `{meta['regime']}`, tools `{meta['tools']}`): the robot's "
            "endoscope view rendered by the teleoperation loop, scripted SpaceMouse masters "
            "through the mapping, RCM IK and simulation following the study's protocol "
            "(hover, a held level in every 1 N bin in random order, traction, unload) on "
            "their instrument's measured force; camera module pose, tip start, textures, "
            "lights, lens and camera jitter drawn per sequence"
            + (", stiffness too" if meta["regime"] == "cross-specimen" else "")
            + ". One row per instrument and frame (the true tip-tissue contact force at "
            "mid-exposure, the tip's pixel through the lens, its visibility); the network "
            "reads a region of interest around each tip. " + common
        )
    return (
        f"`silsim dataset` (seed {meta['seed']}, {meta['sequences']} sequences, views "
        f"{', '.join(meta['views'])}, {meta['specimens']} specimen textures): the bench "
        "indentation scene, graded elastic shell, true tip-tissue contact force as label. "
        f"Protocol: `{json.dumps(meta['protocol'])}`. Per sequence: camera jitter, light "
        "40-150 % and tint, tissue colour/specularity, stiffness (Young 2.0e5-4.0e5 Pa, "
        f"foundation x0.75-1.25). Frames: {frames}; test sequences "
        f"{tr['split']['test_sequences']}."
    )


def _ratio_interval(ci95: dict) -> str:
    """' (95 % CI a-b; whole sequences c-d)' of the ratio to the floor, each part only where
    the file has it ('' for a file written before either)."""
    ci, whole = ci95.get("floor_ratio"), ci95.get("floor_ratio_by_sequence")
    if not ci:
        return ""
    tail = f"; whole sequences {_f(whole['low'], 2)}-{_f(whole['high'], 2)}" if whole else ""
    return f" ({100 * ci['level']:.0f} % CI {_f(ci['low'], 2)}-{_f(ci['high'], 2)}{tail})"


def _regime_section(m: dict) -> list[str]:
    floor = m.get("oracle_floor") or {}
    lines = [
        f"Regime `{m.get('regime')}`; region of interest half width "
        f"{1000 * float(m.get('roi_half_width_m') or 0):.0f} mm at the tip's depth; "
        f"{m.get('unknown_frames', 0)} rows of the part had their tip out of view or hidden "
        "(Unknown, never scored).",
    ]
    if floor.get("mae_n") is not None:
        lines += [
            "",
            f"Depth oracle on the same frames (`oracle_floor_mae_n`, {floor['method']}): MAE "
            f"{_f(floor['mae_n'])} N (by 1 N bin {floor.get('mae_by_1n_bin')}); the model's "
            f"MAE is {_f(m['mae_n'] / floor['mae_n'], 2)} x that floor"
            + _ratio_interval(m.get("ci95", {}))
            + (" (target <= 1.2 x)." if m.get("regime") == "cross-specimen" else "."),
        ]
    if floor.get("miss_red"):
        why = (
            "it cannot see the stiffness drawn per sequence"
            if m.get("regime") == "cross-specimen"
            else f"held levels just above {RED_MIN_N} N are missed by an error of a few "
            "hundredths of a newton"
        )
        lines.append(
            f"The same oracle's Miss-Red {_rate(floor['miss_red'])}, False-Red "
            f"{_rate(floor['false_red'])}: {why}."
        )
    return lines


def _warning_line(w: dict | None) -> list[str]:
    """The band rates as the interface shows them (absent from files written before them)."""
    if not w:
        return []
    return [
        f"- As the interface shows it (a withheld number warns High/Unknown, as the loop's "
        f"summary counts): Miss-Red {_rate(w['miss_red'])}; warned while not Red "
        f"{_rate(w['false_warning'])}."
    ]


def _gate_row(name: str, g: dict) -> str:
    c = g["caught"]
    return (
        f"| {name} | {g['n']} | {_f(g.get('coverage'))} | {_f(g.get('withheld_share'))} | "
        f"{g['n_error_above_tolerance']} | {_rate(c) if c.get('n') else 'n/a (none)'} |"
    )


def _uncertainty_section(m: dict) -> list[str]:
    u = m.get("uncertainty")
    if not u:
        return ["Not reported."]
    out = [
        f"Method `{u['method']}`. Coverage of the +-z sigma intervals at their nominal level "
        "(target >= 0.90) and the share of estimates with |error| > 0.5 N the gate withholds "
        "(High/Unknown; target >= 90 %):",
        "",
        "| frames | n | coverage | withheld | abs error > 0.5 N | withheld of those |",
        "|---|---|---|---|---|---|",
        _gate_row("held-out", u["held_out"]),
    ]
    for r in m.get("perturbations", []):
        if r.get("coverage") is not None:
            n_bad = r["n_error_above_tolerance"]
            caught = r.get("caught_error_above_tolerance")
            shown = "n/a (none)" if not n_bad else f"{100 * caught:.1f} % of {n_bad}"
            out.append(
                f"| {r['kind']} {r['level']} | {r['n']} | {_f(r['coverage'])} | "
                f"{_f(r['withheld_fraction'])} | {n_bad} | {shown} |"
            )
    if u.get("ood"):
        out.append(
            _gate_row(f"out of distribution ({Path(u['ood']['dataset']).name})", u["ood"]["gate"])
        )
    return out


def _comparators_section(m: dict) -> list[str]:
    c = m.get("comparators")
    if not c:
        return ["Not run (evaluate without --comparators)."]
    out = [
        f"The study's section 3.2 comparators on the same {c['n_frames']} frames (fitted on "
        "the training part); median across sequences, overall MAE with its 1 s "
        "block-bootstrap 95 % CI, paired Wilcoxon on per-sequence MAE against the CNN:",
        "",
        "| model | median seq MAE [N] | median seq RMSE [N] | MAE [N] (95 % CI) | Wilcoxon p | "
        "effect r | seeds |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in c["table"]:
        lo, hi = r["mae_ci95_n"]
        out.append(
            f"| {r['model']} | {_f(r['median_seq_mae_n'])} | {_f(r['median_seq_rmse_n'])} | "
            f"{_f(r['mae_n'])} ({_f(lo)}-{_f(hi)}) | {_f(r['wilcoxon_p'], 4)} | "
            f"{_f(r['effect_r'], 2)} | {r['seeds']} |"
        )
    vs_control = c.get("of2", {}).get("wilcoxon_vs_control")
    if vs_control:
        out += [
            "",
            "of2_control is OF-2's control: the same fine-tune from the same weights without the "
            "flow channel. Both are read as trained (fp32 torch, one pass, no mirror), the CNN as "
            f"shipped. OF-2 against its control: Wilcoxon p {_f(vs_control['p_value'], 4)}, "
            f"effect r {_f(vs_control['effect_r'], 2)} ({vs_control['n_sequences']} sequences).",
        ]
    return out


def _augment_text(cfg: dict) -> str:
    if not cfg["augment"]:
        return "no augmentation"
    preset = cfg.get("augment_preset", "paper")
    if preset == "paper":
        return "the paper's augmentations"
    return f"the {preset} augmentations (perception/data/augment.py)"


def _input_norm_text(cfg: dict) -> str:
    if cfg.get("input_norm", "imagenet") == "imagenet":
        return ""
    return f", input normalised {cfg['input_norm'].replace('_', ' ')}"


def _appearance_text(cfg: dict) -> str:
    share = cfg.get("appearance_p", 0.0)
    if not share:
        return ""
    weights = cfg.get("appearance_weights")
    kinds = ("haze", "stains", "highlights", "cut-outs")
    if weights:
        mix = " : ".join(f"{k} {w:g}" for k, w in zip(kinds, weights, strict=True))
        return f", appearance randomisation ({mix}) on {share:.0%} of crops"
    return f", appearance randomisation ({', '.join(kinds)}) on {share:.0%} of crops"


def _oversample_text(cfg: dict) -> str:
    factor = cfg.get("oversample_factor", 1.0)
    if factor == 1:
        return ""
    return f", frames at or above {cfg['oversample_from_n']:g} N drawn {factor:g} x as often"


def _history_table(hist: list) -> list[str]:
    return [
        "| epoch | train loss | train MAE [N] | val loss | val MAE [N] | lr |",
        "|---|---|---|---|---|---|",
        *[
            f"| {h[0]} | {h[1]:.4f} | {h[2]:.3f} | {h[3]:.4f} | {h[4]:.3f} | {h[5]:.1e} |"
            for h in hist
        ],
    ]


def _initialisation_section(src: dict | None) -> list[str]:
    """Where a fine-tuned run's weights started: that run's own training, recursively."""
    if not src:
        return []
    cfg, hist = src.get("config", {}), src.get("history", [])
    out = [
        f"Fine-tuned from `{src['checkpoint']}`: {len(hist)} epochs in "
        f"{(src.get('train_time_s') or 0.0) / 60:.1f} min, Adam lr {cfg.get('lr')}, best epoch "
        f"{src.get('best_epoch')}{_appearance_text(cfg)}{_oversample_text(cfg)}; its epochs:",
        "",
        *_history_table(hist),
        "",
    ]
    return out + _initialisation_section(src.get("initialised_from"))


def _sigma_text(ck: dict) -> str:
    """Where sigma comes from: the MC-dropout spread, or the calibrated cues (and whether the
    spread is among those the fit weighs: the estimator draws it only then)."""
    u = ck.get("uncertainty") or {}
    if not u:
        return f"MC-dropout on the head ({ck['mc_samples']} samples) gives sigma"
    cal = CalibratedUncertainty.from_payload(u)
    words = {
        "mc_sigma_n": "the head's MC-dropout spread",
        "mahalanobis": "the embedding's Mahalanobis distance",
        "residual": "its distance off the principal subspace",
        "force_n": "the estimate",
    }
    weighed = [words[c] for c, w in zip(CUES, cal.coef, strict=True) if w > 0]
    text = f"sigma is calibrated (perception/runtime/calibrated.py) on {' and '.join(weighed)}"
    if cal.reads_mc_sigma:
        return f"{text} (MC-dropout, {ck['mc_samples']} samples)"
    return f"{text}; the fit gave the head's MC-dropout spread no weight, so it is not drawn"


def _mirror_text(ck: dict) -> str:
    """The test-time mirror, when the checkpoint asks for it (perception.runtime.estimator)."""
    if not ck.get("test_time_mirror", False):
        return ""
    text = (
        ", read with its left-right mirror (the backbone embeds both in one batch; the head "
        "and the calibrated uncertainty read their mean embedding)"
    )
    if ck.get("uncertainty_unmirrored"):
        text += (
            " except in the real-time loop, which reads the crop alone on the calibration "
            "fitted for that reading"
        )
    return text


def model_card(
    checkpoint: str,
    metrics: dict,
    transfer: dict | None,
    bench: dict | None,
    floor: dict | None,
    commands: str,
    notes: str = "",
) -> str:
    import torch

    ck = torch.load(checkpoint, map_location="cpu", weights_only=True)
    tr = ck["training"]
    cfg, meta, hist = tr["config"], tr["dataset_meta"], tr["history"]
    # the run's own choice: a resume re-validates the saved best (precise BN), so its
    # history row may not be the lowest loss the table shows
    best_epoch = int(tr.get("best_epoch") or min(hist, key=lambda h: h[3])[0])
    best = hist[best_epoch - 1]
    lines = [
        "# Model card: image-only tool-tissue force regressor (shipped)",
        "",
        f"`{Path(checkpoint).name}`: {ck['architecture']} (EfficientNetV2-B0 backbone + GAP + "
        "Dense(1024, ReLU) + Dense(1)), 7,171,473 trainable parameters, trained here from "
        f"scratch (no ImageNet weights can be had), {ck['weights_dtype']} weights, input "
        f"{ck['input_size_px']} x {ck['input_size_px']} RGB in [0, 1]{_mirror_text(ck)}; "
        f"{_sigma_text(ck)}; guardrails clip to "
        f"[0, {FORCE_RANGE_MAX_N:g}] N and withhold the value (High/Unknown) at "
        f">= {RED_MIN_N:g} N or sigma > {_gate_text(ck)}.",
        "",
        "Every figure below is read from a measured file by "
        "`python -m perception.evaluation.model_card`.",
        "",
        "## Data",
        "",
        _data_section(tr, meta),
        "",
        "## Training",
        "",
        f"Adam lr {cfg['lr']}, batch {cfg['batch_size']}, MSE loss, early stopping patience "
        f"{cfg['early_stop_patience_epochs']}, plateau x{cfg['plateau_factor']} after "
        f"{cfg['plateau_patience_epochs']} epochs (min {cfg['min_lr']}), "
        f"{_augment_text(cfg)}{_appearance_text(cfg)}{_oversample_text(cfg)}"
        f"{_input_norm_text(cfg)}; "
        f"{len(hist)} epochs in {tr['train_time_s'] / 60:.1f} min on {tr['threads']} CPU thread(s) "
        f"(torch {tr['torch']}); best epoch {best[0]} (val MAE {best[4]:.3f} N at its epoch, "
        f"{ck['metrics'].get('val_mae_final_n', best[4]):.3f} N as shipped); stopped "
        f"early: {tr['stopped_early']}. Curve: `{Path(checkpoint).stem}_curve.png`.",
        "",
        *_history_table(hist),
        "",
        *_initialisation_section(tr.get("initialised_from")),
        "## Held-out test sequences",
        "",
        *_metrics_section(metrics),
        "",
        "## Stress tests (held-out test frames, seeded)",
        "",
        *_perturb_section(metrics),
        "",
    ]
    if tr["dataset_meta"].get("scene") == "robot":
        lines += [
            "## Regime and region of interest",
            "",
            *_regime_section(metrics),
            "",
            "## Uncertainty",
            "",
            *_uncertainty_section(metrics),
            "",
            "## Comparators",
            "",
            *_comparators_section(metrics),
            "",
        ]
    if transfer:
        t = transfer["cnn"]["regression"]
        lines += [
            "## Transfer: the same sequences regenerated by the final code",
            "",
            # the folder's name: where it lay on the measuring machine is no path of the repo
            f"{transfer['n_frames']} test frames of `{Path(transfer['dataset']).name}`: MAE "
            f"{_f(t['mae'])} N, RMSE {_f(t['rmse'])} N, R2 {_f(t['r2'])}.",
            "",
        ]
    if floor:
        lines += [
            "## Why the accuracy target is out of reach here: the stiffness floor",
            "",
            f"Over {floor['draws']} stiffness draws of the dataset's range the force at "
            f"6 mm depth spans {min(floor['force_at_6mm_n']):.2f}-"
            f"{max(floor['force_at_6mm_n']):.2f} N. An oracle that knows the exact "
            "indentation depth but not the (invisible) stiffness has MAE "
            f"{floor['depth_oracle_mae_n']:.3f} N (by 1 N bin: "
            f"{floor['depth_oracle_mae_by_1n_bin']}): no estimator that reads depth "
            "from the image can do better on average (`python examples/"
            "stiffness_floor.py --json`).",
            "",
        ]
    if bench:
        lines += [
            "## Per-prediction latency (preprocess + network + head + guardrails)",
            "",
            *_bench_section(bench),
            "",
        ]
    if notes:
        lines += [notes.strip(), ""]
    lines += ["## Reproduce", "", "```", commands.strip(), "```", ""]
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--metrics", required=True)
    p.add_argument("--transfer")
    p.add_argument("--bench")
    p.add_argument("--floor")
    p.add_argument("--commands", required=True, help="file holding the reproduce commands")
    p.add_argument("--notes", help="markdown appended before Reproduce (choices, provenance)")
    p.add_argument("--out", required=True)
    a = p.parse_args()

    def read(path: str | None) -> dict | None:
        return json.loads(Path(path).read_text()) if path else None

    text = model_card(
        a.checkpoint,
        read(a.metrics),
        read(a.transfer),
        read(a.bench),
        read(a.floor),
        Path(a.commands).read_text(),
        Path(a.notes).read_text() if a.notes else "",
    )
    Path(a.out).write_text(text)


if __name__ == "__main__":
    main()
