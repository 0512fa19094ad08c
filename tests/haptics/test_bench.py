"""`silsim bench haptics`: the lag/noise table is deterministic and matches the theory."""

import json

import pytest

from haptics.bench import run_bench
from teleop.cli import main as silsim

DT = 1 / 6


@pytest.fixture(scope="module")
def result():
    return run_bench("paper", noise_sigma_n=0.1, seed=0)


def test_mean5_matches_its_closed_form(result):
    m = result["smoothers"]["mean5"]
    assert m["step_lag_s"] == pytest.approx(4 * DT)  # 90 % first reached by the 5th sample
    assert m["ramp_lag_s"] == pytest.approx(2 * DT)  # (window - 1) / 2 samples
    assert m["overshoot_n"] == 0.0
    assert m["noise_std_n"] == pytest.approx(0.1 / 5**0.5, rel=0.15)


def test_kalman_trades_noise_for_lag_and_wins_on_mixed_sigma(result):
    mean5 = result["smoothers"]["mean5"]
    for name in ("kalman_cv", "kalman_rw"):
        k = result["smoothers"][name]
        assert k["step_lag_s"] < mean5["step_lag_s"]
        assert k["ramp_lag_s"] < mean5["ramp_lag_s"]
        assert mean5["noise_std_n"] < k["noise_std_n"] < 0.1  # still below the raw noise
        # sigma weighting: samples that say they are 10x noisier barely count
        assert k["noise_std_mixed_n"] < 0.5 * mean5["noise_std_mixed_n"]
    assert result["smoothers"]["kalman_cv"]["ramp_lag_s"] == pytest.approx(0.0, abs=1e-3)


def test_full_mapping_lag_within_bound_and_device_zoh(result):
    paper = result["preset_mapping"]
    assert paper["preset"] == "paper" and paper["smoother"] == "mean"
    assert paper["step_lag_90_s"] <= paper["step_lag_bound_s"] + 1e-9
    # the 4 Hz servo adds at most one servo period (0.25 s) of zero-order hold
    assert paper["step_lag_90_s"] <= paper["device_step_lag_90_s"]
    assert paper["device_step_lag_90_s"] <= paper["step_lag_90_s"] + 0.25 + 1e-9


def test_deterministic(result):
    assert run_bench("paper", noise_sigma_n=0.1, seed=0) == result


def test_cli_prints_one_json_object(capsys):
    assert silsim(["bench", "haptics", "--json"]) == 0
    out = capsys.readouterr().out
    data = json.loads(out)
    assert set(data["smoothers"]) == {"mean5", "kalman_cv", "kalman_rw"}
    assert out.count("\n") == 1


def test_cli_bad_preset_is_a_user_error(capsys):
    assert silsim(["bench", "haptics", "--preset", "nope"]) == 2
    assert "available presets" in capsys.readouterr().err


@pytest.mark.parametrize(
    "bad", [["--noise-sigma-n", "-1"], ["--noise-sigma-n", "nan"], ["--seed", "-1"]]
)
def test_cli_bad_noise_or_seed_is_a_user_error(capsys, bad):
    assert silsim(["bench", "haptics", *bad]) == 2
    err = capsys.readouterr().err
    assert "valid" in err and "Traceback" not in err
