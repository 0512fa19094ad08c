"""The robot-view checkpoint that ships (perception/models/robot) is the default: it reads a
region of interest around each tip of the loop's own endoscope view, and its card is exactly
what its measured files give."""

import json

import numpy as np
import pytest

from perception.model.checkpoint import load_checkpoint
from perception.runtime.shipped import MODEL_CARD, ROBOT_MODEL_DIR, SHIPPED_CHECKPOINT


def test_the_default_checkpoint_is_the_robot_view_model():
    ck = load_checkpoint(SHIPPED_CHECKPOINT)
    assert SHIPPED_CHECKPOINT.parent == ROBOT_MODEL_DIR
    assert ck.input_size_px == 64 and ck.roi_half_width_m == pytest.approx(0.016)
    meta = ck.training["dataset_meta"]
    assert meta["scene"] == "robot" and meta["regime"] == "specimen"
    assert ck.training["split"]["kind"] == "sequence"
    assert ck.uncertainty is not None  # calibrated sigma and gate (--calibrate)
    # read with the mirror offline, alone in the live loop: a fit for each, both fitted on
    # nuisance copies (without them the gate let most stress-made errors through)
    assert ck.test_time_mirror and ck.uncertainty_unmirrored
    assert ck.uncertainty["nuisance_copies"] and ck.uncertainty_unmirrored["nuisance_copies"]


def test_robot_model_card_is_exactly_what_the_measured_files_give():
    from perception.evaluation.model_card import model_card

    def read(name):
        return json.loads((ROBOT_MODEL_DIR / "eval" / name).read_text())

    text = model_card(
        str(SHIPPED_CHECKPOINT),
        read("metrics.json"),
        None,
        read("bench_perception.json"),
        None,
        (ROBOT_MODEL_DIR / "reproduce.sh").read_text(),
        (ROBOT_MODEL_DIR / "NOTES.md").read_text(),
    )
    assert text == MODEL_CARD.read_text()


def test_the_loops_cnn_follows_the_pressing_tip():
    """indentation with the default CNN: the right tool's estimates follow its true force
    while it presses (the held levels ~1-3 N), and the parked left tool reads low."""
    from teleop.estimators.factory import make_estimator
    from teleop.loop import LockstepLoop
    from teleop.scenarios.scenario import load_scenario

    sc = load_scenario("indentation")
    est = make_estimator("cnn")
    res = LockstepLoop(sc, est, seconds=10.0).run()
    right = [e for e in res.estimates if e.side == "right" and np.isfinite(e.force_est_n)]
    left = [e for e in res.estimates if e.side == "left" and np.isfinite(e.force_est_n)]
    assert len(right) > 40 and len(left) > 40
    y = np.array([e.force_true_n for e in right])
    p = np.array([e.force_est_n for e in right])
    assert y.max() > 2.5  # it did press
    assert np.corrcoef(y, p)[0, 1] > 0.9
    assert float(np.mean(np.abs(p - y))) < 0.4
    assert float(np.mean([e.force_est_n for e in left])) < 0.5


def test_the_card_names_the_appearance_mix_a_run_trained_with():
    from perception.evaluation.model_card import _appearance_text

    weighted = {"appearance_p": 0.5, "appearance_weights": [3, 1, 1, 1]}
    assert _appearance_text(weighted) == (
        ", appearance randomisation (haze 3 : stains 1 : highlights 1 : cut-outs 1) on 50% of crops"
    )
    uniform = _appearance_text({"appearance_p": 0.3})
    assert uniform.endswith("(haze, stains, highlights, cut-outs) on 30% of crops")
    assert _appearance_text({"appearance_p": 0.0, "appearance_weights": [3, 1, 1, 1]}) == ""


def test_the_card_names_the_oversampling_a_run_trained_with():
    from perception.evaluation.model_card import _oversample_text

    oversampled = {"oversample_from_n": 4.0, "oversample_factor": 3.0}
    assert _oversample_text(oversampled) == ", frames at or above 4 N drawn 3 x as often"
    assert _oversample_text({"oversample_from_n": 0.0, "oversample_factor": 1.0}) == ""
    assert _oversample_text({}) == ""  # a run from before the option


def test_the_card_names_the_test_time_mirror_a_checkpoint_asks_for():
    from perception.evaluation.model_card import _mirror_text

    assert "left-right mirror" in _mirror_text({"test_time_mirror": True})
    both = _mirror_text({"test_time_mirror": True, "uncertainty_unmirrored": {"q": 1.0}})
    assert "real-time loop" in both and "real-time" not in _mirror_text({"test_time_mirror": True})
    assert _mirror_text({"test_time_mirror": False}) == _mirror_text({}) == ""


def test_the_card_says_why_the_depth_oracle_misses_red_in_each_regime():
    """In `specimen` the oracle misses levels a hair above 4.5 N; in `cross-specimen` it
    misses the stiffness it cannot see (the shipped measured files of both regimes)."""
    from perception.evaluation.model_card import _regime_section

    def text(name):
        return "\n".join(_regime_section(json.loads((ROBOT_MODEL_DIR / "eval" / name).read_text())))

    specimen, cross = text("metrics.json"), text("cross_specimen_metrics.json")
    assert "just above 4.5 N" in specimen and "stiffness" not in specimen
    assert "cannot see the stiffness" in cross and "just above" not in cross


def test_the_card_gives_the_red_rates_as_the_interface_shows_them():
    from perception.evaluation.model_card import _warning_line

    p = {"k": 2, "n": 40, "rate": 0.05, "ci_low": 0.014, "ci_high": 0.165}
    (line,) = _warning_line({"miss_red": p, "false_warning": p})
    assert "withheld number warns" in line and line.count("5.0 % (2/40") == 2
    assert _warning_line(None) == []  # a metrics file written before these rates


def test_the_card_gives_each_bins_signed_error_when_the_file_has_it():
    """MAE hides the sign: a bias column per force bin, and none for a file written before it."""
    from perception.evaluation.model_card import _metrics_section

    # the 2026-12-17 weights' card file, written before the bias column
    m = json.loads((ROBOT_MODEL_DIR / "eval" / "before_longer_fine_tune_metrics.json").read_text())
    before = "\n".join(_metrics_section(m))
    assert "| bin [N] | frames | MAE [N] | RMSE [N] |\n" in before and "bias [N]" not in before
    for k, b in enumerate(m["cnn"]["per_bin"]):
        b["bias_n"] = 0.25 if k == 5 else -0.1  # 2.5-3.0 N over-read, the rest under
    text = "\n".join(_metrics_section(m))
    assert "| MAE [N] | RMSE [N] | bias [N] |" in text
    assert "| 2.5-3.0 | 472 | 0.241 | 0.282 | +0.250 |" in text
    assert text.count("| -0.100 |") == sum(1 for b in m["cnn"]["per_bin"] if b["n"]) - 1


def test_the_card_gives_the_ratio_to_the_floor_its_intervals_when_the_file_has_them():
    from perception.evaluation.model_card import _regime_section

    m = json.loads((ROBOT_MODEL_DIR / "eval" / "cross_specimen_metrics.json").read_text())
    assert "x that floor (target <= 1.2 x)." in "\n".join(_regime_section(m))  # no interval
    m["ci95"]["floor_ratio"] = {"estimate": 1.27, "low": 1.181, "high": 1.346, "level": 0.95}
    assert "x that floor (95 % CI 1.18-1.35) (target <= 1.2 x)." in "\n".join(_regime_section(m))
    # and over whole sequences, where the file has that too (the spread between test sets)
    m["ci95"]["floor_ratio_by_sequence"] = {"estimate": 1.27, "low": 1.04, "high": 1.412}
    text = "\n".join(_regime_section(m))
    assert "x that floor (95 % CI 1.18-1.35; whole sequences 1.04-1.41) (target <= 1.2 x)." in text
