"""The depth-oracle floor: exact when force is a function of depth, positive across stiffness."""

import numpy as np
import pytest

from perception.errors import InvalidConfig
from perception.evaluation.oracle_floor import fit_depth_oracle, oracle_floor


def test_oracle_is_exact_when_force_follows_depth():
    rng = np.random.default_rng(0)
    d = rng.uniform(0.0, 0.009, 4000)
    f = 5.0 * (d / 0.009) ** 1.5
    floor = oracle_floor(d[:3000], f[:3000], d[3000:], f[3000:])
    assert floor.mae_n < 0.02 and floor.n_frames == 1000 and floor.n_fit_frames == 3000
    assert floor.miss_red.n == int(np.sum(f[3000:] >= 4.5)) and floor.miss_red.rate < 0.1


def test_two_stiffnesses_at_one_depth_leave_a_floor():
    d = np.linspace(0.0, 0.009, 500)
    soft, stiff = 4.0 * d / 0.009, 5.0 * d / 0.009  # two specimens: 20 % apart
    depth, force = np.r_[d, d], np.r_[soft, stiff]
    floor = oracle_floor(depth, force, depth, force)
    # E[F | d] is their mean: each errs by half the gap, 0.5 * d / 0.009 N on average 0.25 N
    assert floor.mae_n == pytest.approx(0.25, abs=0.01)
    assert floor.mae_by_1n_bin["0-1"] < floor.mae_by_1n_bin["4-5"]
    # the stiff specimen's Red frames (>= 4.5 N from 8.1 mm) read at the mean: all but the
    # deepest are missed, and the soft one never reaches 4.5 N to raise a false Red
    assert floor.miss_red.n == int(np.sum(force >= 4.5)) > 40
    assert floor.miss_red.rate > 0.9 and floor.false_red.k == 0


def test_oracle_is_non_decreasing_and_skips_nan():
    d = np.array([0.001, 0.0011, 0.002, 0.0021, 0.003, np.nan])
    f = np.array([1.0, 1.0, 0.5, 0.5, 2.0, 9.0])  # a dip: pooled, never decreasing
    o = fit_depth_oracle(d, f)
    assert np.all(np.diff(o.force_n) >= 0) and o.force_n[0] == pytest.approx(0.75)
    with pytest.raises(InvalidConfig, match="depth_m"):
        fit_depth_oracle([np.nan, 0.001], [1.0, 1.0])
    with pytest.raises(InvalidConfig, match="eval_depth_m"):
        oracle_floor(d, f, [np.nan], [1.0])
