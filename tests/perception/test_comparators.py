"""The study's comparators on the tiny synthetic set: features, ridge, TCN-5, the table."""

import numpy as np
import pytest

from perception.errors import InvalidConfig, UnknownChoice
from perception.evaluation.comparators import ComparatorConfig
from perception.evaluation.comparators.contour import CONTOUR_FEATURES, contour_features
from perception.evaluation.comparators.flow import FLOW_FEATURES, flow_features
from perception.evaluation.comparators.ridge import fit_ridge, fit_ridge_on_val
from perception.evaluation.comparators.tcn import causal_windows
from perception.evaluation.evaluate import EvaluateConfig, evaluate
from tests.perception.synthetic import disc_image


def test_flow_sees_motion_and_nothing_from_the_future():
    rng = np.random.default_rng(0)
    still = [disc_image(2.0, 64, np.random.default_rng(1), "frontal")] * 4
    f = flow_features(still, np.arange(4) / 7.5, size_px=64)
    assert f.shape == (4, len(FLOW_FEATURES)) and np.abs(f[:, :2]).max() < 0.05
    growing = [disc_image(x, 64, rng, "frontal") for x in (0.5, 1.5, 2.5, 3.5)]
    g = flow_features(growing, np.arange(4) / 7.5, size_px=64)
    assert g[0, 0] == 0.0 and g[1:, 0].min() > f[1:, 0].max()  # the disc's edge moves
    head = flow_features(growing[:3], np.arange(3) / 7.5, size_px=64)
    np.testing.assert_array_equal(head, g[:3])  # causal: later frames change nothing before


def test_contour_features_follow_the_dent():
    rng = np.random.default_rng(0)
    small = contour_features(disc_image(0.5, 64, rng, "frontal"), (32.0, 32.0), 64)
    big = contour_features(disc_image(4.5, 64, rng, "frontal"), (32.0, 32.0), 64)
    assert small.shape == (len(CONTOUR_FEATURES),)
    v = CONTOUR_FEATURES.index("patch_v_mean")
    assert big[v] < small[v]  # the darker disc fills more of the contact patch


def test_ridge_recovers_a_linear_law_and_picks_alpha_on_val():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(200, 3))
    y = 1.0 + x @ np.array([0.5, -0.2, 0.0]) + rng.normal(0, 0.01, 200)
    r = fit_ridge(x, y, 1e-3)
    assert np.abs(r.predict(x) - y).mean() < 0.02
    best = fit_ridge_on_val(x[:150], y[:150], x[150:], y[150:])
    assert best.alpha <= 1.0
    with pytest.raises(InvalidConfig, match="alpha"):
        fit_ridge(x, y, 0.0)


def test_causal_windows_repeat_the_first_frame():
    w = causal_windows({"a": [7, 3, 9], "b": [1]})
    assert w[7] == [7] * 5 and w[9] == [7, 7, 7, 3, 9] and w[1] == [1] * 5


def test_comparators_on_the_same_split_beside_the_cnn(tiny_dataset, trained, tmp_path):
    cfg = EvaluateConfig(
        baselines=False, progress=False, threads=1, backend="torch",
        comparators=("flow_ridge", "contour_ridge", "tcn5"), comparator_seeds=2,
    )  # fmt: skip
    m = evaluate(tiny_dataset, trained.checkpoint_path, tmp_path / "c", cfg).metrics
    c = m["comparators"]
    assert [r["model"] for r in c["table"]] == ["cnn", "flow_ridge", "contour_ridge", "tcn5"]
    assert c["cnn"]["mae_n"] == pytest.approx(m["mae_n"])  # the same frames and estimates
    assert c["n_frames"] == m["n_frames"] == 16
    for name in ("flow_ridge", "contour_ridge", "tcn5"):
        w = c[name]["wilcoxon_vs_cnn"]
        assert w["n_sequences"] == 2 and 0.0 <= w["p_value"] <= 1.0
        ci = c[name]["ci95"]["mae_n"]
        assert ci["low"] <= c[name]["mae_n"] <= ci["high"] or c[name]["seeds"] > 1
    assert len(c["tcn5"]["median_seq_mae_n_by_seed"]) == 2
    # the disc's size is the force here: the contour features read it well
    assert c["contour_ridge"]["mae_n"] < 0.6
    with pytest.raises(UnknownChoice, match="tcn5"):
        ComparatorConfig(which=("rcnn",))


def test_time_order_follows_each_instrument_of_a_robot_sequence():
    """Rows of both tools share a sequence and its times: flow and TCN-5 windows must run
    along one tool's crops (never left, right, left, ...)."""
    from perception.data.dataset import FrameRecord
    from perception.evaluation.comparators.run import _time_order

    recs = [
        FrameRecord(f"f{k}", 0.0, f"p{k}", "rob0000", "endoscope", (k // 2) / 6.0, tool)
        for k, tool in enumerate(["left", "right"] * 4)
    ]
    order = _time_order(recs, range(len(recs))[::-1])
    assert order == {"rob0000/left": [0, 2, 4, 6], "rob0000/right": [1, 3, 5, 7]}
    windows = causal_windows(order)
    assert windows[6] == [0, 0, 0, 2, 4, 6][-5:]  # the left tool's past only
