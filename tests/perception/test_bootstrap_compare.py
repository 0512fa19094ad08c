"""1 s block-bootstrap intervals and the paired Wilcoxon comparison of per-sequence MAE."""

import numpy as np
import pytest

from perception.errors import InvalidConfig
from perception.evaluation.bootstrap import (
    block_bootstrap_ci,
    block_bootstrap_ratio,
    block_ids,
    sequence_bootstrap_ratio,
)
from perception.evaluation.compare import paired_wilcoxon


def test_block_ids_cut_each_sequence_into_1s_blocks():
    t = np.r_[np.arange(0, 2.5, 0.5), np.arange(10, 11.5, 0.6)]
    seq = ["a"] * 5 + ["b"] * 3
    assert block_ids(t, seq).tolist() == [0, 0, 1, 1, 2, 3, 3, 4]
    with pytest.raises(InvalidConfig, match="block_s"):
        block_ids(t, seq, 0.0)


def _series(rng, n_seq=8, n=60, dt=1 / 7.5, correlated=True):
    t, seq, y, p = [], [], [], []
    for s in range(n_seq):
        ts = np.arange(n) * dt
        truth = 2.5 + 2 * np.sin(ts)
        # correlated error: slow drift (whole blocks err together); iid otherwise
        err = (
            np.repeat(rng.normal(0, 0.3, n // 8 + 1), 8)[:n]
            if correlated
            else rng.normal(0, 0.3, n)
        )
        t.append(ts), seq.append([f"s{s}"] * n), y.append(truth), p.append(truth + err)
    return [np.concatenate(x) for x in (t, seq, y, p)]


def test_interval_holds_the_estimate_repeats_and_widens_under_autocorrelation():
    rng = np.random.default_rng(1)
    t, seq, y, p = _series(rng)
    ci = block_bootstrap_ci(t, seq, y, p, seed=3)
    for name in ("mae_n", "rmse_n", "r2", "bias_n"):
        assert ci[name].low <= ci[name].estimate <= ci[name].high
    assert ci["mae_n"].estimate == pytest.approx(np.mean(np.abs(p - y)))
    assert ci["r2"].estimate == pytest.approx(
        1 - np.sum((p - y) ** 2) / np.sum((y - y.mean()) ** 2)
    )
    assert block_bootstrap_ci(t, seq, y, p, seed=3) == ci  # seeded
    # the same errors in 1 s blocks vs one frame per block: blocks give the honest, wider CI
    iid = block_bootstrap_ci(t, seq, y, p, block_s=1e-3, seed=3)
    assert iid["bias_n"].n_blocks == len(t) > ci["bias_n"].n_blocks
    width = ci["bias_n"].high - ci["bias_n"].low
    assert width > 1.5 * (iid["bias_n"].high - iid["bias_n"].low)


def test_the_proportional_bias_slope_and_its_honest_interval():
    from perception.evaluation.metrics import bland_altman

    rng = np.random.default_rng(4)
    t, seq, y, p = _series(rng)
    ci = block_bootstrap_ci(t, seq, y, p, seed=3)["prop_slope"]
    ba = bland_altman(y, p)
    assert ci.estimate == pytest.approx(ba.prop_slope)  # the same least-squares slope
    assert ci.low <= ci.estimate <= ci.high
    # the errors drift in runs of 8 frames: frame by frame the interval is far too narrow
    assert ci.high - ci.low > 1.5 * (ba.prop_slope_ci_high - ba.prop_slope_ci_low)


def test_a_constant_truth_has_no_r2_and_a_non_finite_frame_is_refused():
    t, seq = np.arange(60) / 7.5, ["a"] * 60
    y = np.full(60, 0.1)  # its mean rounds: the sums leave round-off, not 0
    ci = block_bootstrap_ci(t, seq, y, y + 0.05, seed=0)
    assert np.isnan(ci["r2"].estimate) and np.isnan(ci["r2"].low)
    assert ci["mae_n"].estimate == pytest.approx(0.05)
    # a NaN would drop every replicate that drew its block: a biased interval, not an error
    for name, k in (("y_pred", 3), ("y_true", 2), ("t_s", 0)):
        args = [t.copy(), seq, y.copy(), y + 0.05]
        args[k][5] = np.nan
        with pytest.raises(InvalidConfig, match=rf"{name}=.*1 non-finite"):
            block_bootstrap_ci(*args)
    # time stamps and sequence ids not one per value: named, not a numpy broadcasting error
    with pytest.raises(InvalidConfig, match=r"t_s='59 time stamp\(s\)'.*one per value \(60\)"):
        block_bootstrap_ci(t[:-1], seq[:-1], y, y + 0.05)
    with pytest.raises(InvalidConfig, match=r"sequence_ids='59 id\(s\)'.*\(60\)"):
        block_bootstrap_ci(t, seq[:-1], y, y + 0.05)
    with pytest.raises(InvalidConfig, match="one per value"):
        block_bootstrap_ratio(t[:-1], seq[:-1], y, y)


def test_the_ratio_to_the_floor_draws_both_from_the_same_blocks():
    """A model whose every error is 1.3 x the oracle's has the ratio 1.3 in every replicate;
    drawn apart, the two sums would spread it. Non-finite input and a zero floor are refused."""
    rng = np.random.default_rng(2)
    t = np.tile(np.arange(120) / 6.0, 6)
    seq = np.repeat([f"s{k}" for k in range(6)], 120)
    oracle = np.abs(rng.normal(0.0, 0.1, t.size)) * np.repeat(rng.uniform(0.5, 2.0, 6), 120)
    ci = block_bootstrap_ratio(t, seq, 1.3 * oracle, oracle, seed=1)
    assert ci.estimate == pytest.approx(1.3) and ci.high - ci.low < 1e-9
    noisy = block_bootstrap_ratio(t, seq, 1.3 * oracle + rng.uniform(0, 0.1, t.size), oracle)
    assert noisy.low < noisy.estimate < noisy.high and noisy.n_blocks == 6 * 20
    with pytest.raises(InvalidConfig, match="positive sum"):
        block_bootstrap_ratio(t, seq, oracle, np.zeros_like(oracle))
    with pytest.raises(InvalidConfig, match="non-finite"):
        block_bootstrap_ratio(t, seq, np.where(t > 1, oracle, np.nan), oracle)


def test_whole_sequences_carry_the_spread_between_sequences_that_blocks_do_not():
    """Each sequence errs at its own multiple of the oracle (a stiffness the model cannot see):
    1 s blocks, many per sequence, pin the pooled ratio tightly; drawing whole sequences shows
    how far another set of sequences would move it."""
    rng = np.random.default_rng(3)
    t = np.tile(np.arange(120) / 6.0, 12)
    seq = np.repeat([f"s{k}" for k in range(12)], 120)
    oracle = np.abs(rng.normal(0.0, 0.1, t.size)) + 0.01
    model = oracle * np.repeat(np.linspace(0.8, 2.0, 12), 120) + rng.uniform(0, 0.02, t.size)
    blocks = block_bootstrap_ratio(t, seq, model, oracle, seed=1)
    whole = sequence_bootstrap_ratio(t, seq, model, oracle, seed=1)
    assert whole.estimate == pytest.approx(blocks.estimate)
    assert whole.n_blocks == 12 and blocks.n_blocks == 12 * 20 and whole.block_s > 20.0
    assert whole.low < whole.estimate < whole.high
    assert whole.high - whole.low > 2.0 * (blocks.high - blocks.low)
    # one ratio shared by every sequence: no spread to carry
    same = sequence_bootstrap_ratio(t, seq, 1.4 * oracle, oracle)
    assert same.high - same.low < 1e-9
    with pytest.raises(InvalidConfig, match="non-finite"):
        sequence_bootstrap_ratio(np.where(t > 1, t, np.nan), seq, model, oracle)


def test_paired_wilcoxon_on_per_sequence_mae():
    a = {f"s{i}": 0.2 + 0.01 * i for i in range(10)}
    b = {f"s{i}": 0.5 + 0.02 * i for i in range(10)}  # b errs more on every sequence
    res = paired_wilcoxon(a, b)
    assert res.n_sequences == 10 and res.median_difference_n < 0
    assert res.p_value == pytest.approx(2 / 2**10)  # exact: all 10 signs agree
    assert res.effect_r > 0.8
    same = paired_wilcoxon(a, dict(a))
    assert same.p_value == 1.0 and same.effect_r == 0.0
    with pytest.raises(InvalidConfig, match="sequences"):
        paired_wilcoxon({"s0": 0.1}, {"s0": 0.2, "s1": 0.3})
