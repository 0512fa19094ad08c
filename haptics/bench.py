"""`silsim bench haptics` / `python -m haptics.bench`: lag and noise of the smoothers.

Side by side, at the paper's update cadence (6 Hz): the paper's mean of the last 5 estimates
and the Kalman smoother (constant-velocity and random-walk models), on deterministic seeded
signals:
- step_lag_s: time from the first estimate after a noise-free 1 N step to the first output
  at >= 90 % of the step; overshoot_n: the largest output above the new level [N];
- ramp_lag_s: steady-state delay of the output behind a noise-free 0.5 N/s ramp [s];
- noise_std_n: output std for a constant 2 N input with Gaussian noise (std noise_sigma_n,
  reported as each sample's sigma), after a warm-up; noise_std_missing_n: the same with
  20 % of the samples missing (NaN); noise_std_mixed_n: the same level where 20 % of the
  samples are 10x noisier (std 10 * noise_sigma_n) and say so through their sigma.
Also the full mapping (a preset's HapticMapper): the 90 % step lag of the command for a
0 -> 1 N step, the documented bound (haptics.mapper.step_lag_bound_s), and the 90 % lag of
the force the virtual Omega 7 renders at the preset's servo rate (zero-order hold included).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import NamedTuple

import numpy as np

from haptics.command import ForceSample
from haptics.config import HapticConfig, SmootherConfig, load_preset
from haptics.errors import ConfigError
from haptics.mapper import HapticMapper, step_lag_bound_s
from haptics.omega7 import VirtualOmega7
from haptics.smoothers import Smoother, make_smoother
from haptics.validation import number

__all__ = ["MappingFigures", "SmootherFigures", "add_arguments", "main", "run_bench"]

STEP_N = 1.0
RAMP_N_PER_S = 0.5
LEVEL_N = 2.0
WARMUP = 30


class SmootherFigures(NamedTuple):
    step_lag_s: float
    overshoot_n: float
    ramp_lag_s: float
    noise_std_n: float
    noise_std_missing_n: float
    noise_std_mixed_n: float


class MappingFigures(NamedTuple):
    preset: str
    smoother: str
    step_lag_90_s: float
    step_lag_bound_s: float | None
    final_amplitude: float
    device_step_lag_90_s: float
    servo_rate_hz: float


def _rise_time_s(t_s: np.ndarray, y: np.ndarray, t0_s: float, y0: float, y1: float) -> float:
    """First time after t0_s [s] at which y covers 90 % of y0 -> y1, minus t0_s [s]."""
    reached = (t_s >= t0_s - 1e-12) & ((y - y0) >= 0.9 * (y1 - y0) - 1e-12)
    return float(t_s[np.argmax(reached)] - t0_s) if reached.any() else float("inf")


def _run(
    smoother: Smoother, t_s: np.ndarray, z_n: np.ndarray, sigma_n: float | np.ndarray
) -> np.ndarray:
    smoother.reset()
    s_n = np.broadcast_to(np.asarray(sigma_n, dtype=float), t_s.shape)
    return np.array(
        [
            smoother.update(float(z), float(s), float(t))
            for t, z, s in zip(t_s, z_n, s_n, strict=True)
        ]
    )


def smoother_figures(
    smoother: Smoother, rate_hz: float, noise_sigma_n: float, seed: int
) -> SmootherFigures:
    """The lag and noise figures of one smoother at rate_hz [Hz]."""
    dt_s = 1.0 / rate_hz
    t = np.arange(round(6.0 * rate_hz)) * dt_s
    t0_s = 2.0
    step = np.where(t >= t0_s - 1e-12, STEP_N, 0.0)
    y = _run(smoother, t, step, noise_sigma_n)
    step_lag = _rise_time_s(t, y, t0_s, 0.0, STEP_N)
    overshoot = float(max(0.0, np.max(y) - STEP_N))

    t_r = np.arange(round(12.0 * rate_hz)) * dt_s
    ramp = RAMP_N_PER_S * t_r
    y_r = _run(smoother, t_r, ramp, noise_sigma_n)
    tail = t_r > 8.0
    ramp_lag = float(np.mean(ramp[tail] - y_r[tail]) / RAMP_N_PER_S)

    rng = np.random.default_rng(seed)
    t_n = np.arange(600) * dt_s
    z = LEVEL_N + rng.normal(0.0, noise_sigma_n, t_n.size)
    noise = float(np.std(_run(smoother, t_n, z, noise_sigma_n)[WARMUP:]))
    z_missing = np.where(rng.random(t_n.size) < 0.2, np.nan, z)
    noise_missing = float(np.std(_run(smoother, t_n, z_missing, noise_sigma_n)[WARMUP:]))
    sigmas = np.where(rng.random(t_n.size) < 0.2, 10.0 * noise_sigma_n, noise_sigma_n)
    z_mixed = LEVEL_N + rng.normal(0.0, 1.0, t_n.size) * sigmas
    noise_mixed = float(np.std(_run(smoother, t_n, z_mixed, sigmas)[WARMUP:]))
    return SmootherFigures(step_lag, overshoot, ramp_lag, noise, noise_missing, noise_mixed)


def mapping_figures(config: HapticConfig, preset: str, sigma_n: float = 0.1) -> MappingFigures:
    """90 % step lag [s] of the full mapping's command for a 0 -> 1 N step at the cadence."""
    mapper = HapticMapper(config)
    dt_s = 1.0 / config.update_rate_hz
    t = np.arange(round(6.0 * config.update_rate_hz)) * dt_s
    t0_s = 2.0
    u = []
    with VirtualOmega7(config.device) as device:
        for ti in t:
            device.advance_to(ti)
            command = mapper.update(ForceSample(STEP_N if ti >= t0_s - 1e-12 else 0.0, sigma_n, ti))
            device.render(command)
            u.append(command.amplitude)
        device.advance_to(t[-1] + 1.0)
    u_a = np.array(u)
    u0 = float(u_a[t < t0_s - 1e-12][-1])
    log = device.log()
    f_z = log.force_n[:, 2]
    f0 = float(f_z[log.t_s < t0_s - 1e-12][-1]) if np.any(log.t_s < t0_s - 1e-12) else 0.0
    return MappingFigures(
        preset,
        config.smoother.kind,
        _rise_time_s(t, u_a, t0_s, u0, u_a[-1]),
        step_lag_bound_s(config),
        float(u_a[-1]),
        _rise_time_s(log.t_s, f_z, t0_s, f0, float(f_z[-1])),
        config.device.servo_rate_hz,
    )


def run_bench(preset: str = "paper", noise_sigma_n: float = 0.1, seed: int = 0) -> dict:
    """All figures as one JSON-ready dict (ConfigError for a bad noise_sigma_n or seed)."""
    number("noise_sigma_n", noise_sigma_n, 0.0, 1e3)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError("seed", seed, "an integer >= 0")
    config = load_preset(preset)
    rate_hz = config.update_rate_hz
    smoothers = {  # the Kalman filters at the SmootherConfig default q
        "mean5": SmootherConfig(kind="mean", window=5),
        "kalman_cv": SmootherConfig(kind="kalman", kalman_model="constant_velocity"),
        "kalman_rw": SmootherConfig(kind="kalman", kalman_model="random_walk"),
    }
    table = {
        name: smoother_figures(make_smoother(sc), rate_hz, noise_sigma_n, seed)._asdict()
        for name, sc in smoothers.items()
    }
    mapping = {
        name: mapping_figures(config.replace(smoother=sc), preset, noise_sigma_n)._asdict()
        for name, sc in smoothers.items()
    }
    return {
        "update_rate_hz": rate_hz,
        "noise_sigma_n": noise_sigma_n,
        "seed": seed,
        "kalman_q": {name: sc.kalman_q for name, sc in smoothers.items() if sc.kind == "kalman"},
        "smoothers": table,
        "mapping": mapping,
        "preset_mapping": mapping_figures(config, preset, noise_sigma_n)._asdict(),
    }


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", default="paper", help="preset name or .toml path")
    parser.add_argument(
        "--noise-sigma-n",
        type=float,
        default=0.1,
        help="std of the estimate noise [N] (default 0.1)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def main(args: argparse.Namespace) -> int:
    result = run_bench(args.preset, args.noise_sigma_n, args.seed)
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"smoothers at {result['update_rate_hz']} Hz, noise sigma {args.noise_sigma_n} N")
    cols = list(SmootherFigures._fields)
    print(f"{'':12s}" + "".join(f"{c:>21s}" for c in cols))
    for name, row in result["smoothers"].items():
        print(f"{name:12s}" + "".join(f"{row[c]:21.4f}" for c in cols))
    print("full mapping, 90 % step lag of the command [s] (bound):")
    for name, row in result["mapping"].items():
        bound = row["step_lag_bound_s"]
        bound_text = "n/a" if bound is None else f"{bound:.4f}"
        print(
            f"  {name:10s} {row['step_lag_90_s']:.4f} (bound {bound_text}); "
            f"rendered at {row['servo_rate_hz']:g} Hz: {row['device_step_lag_90_s']:.4f}"
        )
    return 0


if __name__ == "__main__":
    _parser = argparse.ArgumentParser(prog="python -m haptics.bench", description=__doc__)
    add_arguments(_parser)
    sys.exit(main(_parser.parse_args()))
