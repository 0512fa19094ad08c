"""Headless demo: an estimate stream through the haptic mapping into a virtual Omega 7.

A 6 Hz force estimate ramps 0 -> 5.5 N -> 0 over 8 s with noise; one frame is NaN (a failed
inference) and one has a large sigma. For each estimate the demo prints the band, the mode
and the command; at the end, how many estimates warned and what the device rendered.

    python examples/haptic_warning_demo.py [--preset paper|default] [--sigma-gate-n 0.3]
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from haptics import ForceSample, HapticMapper, Mode, VirtualOmega7, load_preset


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="paper")
    parser.add_argument(
        "--sigma-gate-n",
        type=float,
        default=0.3,
        help="sigma gate [N] (the validation 95th percentile)",
    )
    parser.add_argument("--quiet", action="store_true", help="only the summary")
    args = parser.parse_args(argv)

    config = load_preset(args.preset).replace(sigma_gate_n=args.sigma_gate_n)
    rng = np.random.default_rng(0)
    t_s = np.arange(48) / config.update_rate_hz
    force_n = 5.5 * np.sin(np.pi * t_s / t_s[-1]) + rng.normal(0.0, 0.05, t_s.size)
    sigma_n = np.full(t_s.size, 0.08)
    force_n[10] = np.nan  # a failed inference
    sigma_n[6] = 0.6  # an uncertain frame (smoke, glare, ...)

    mapper = HapticMapper(config)
    modes = []
    with VirtualOmega7(config.device) as device:
        for t, f, s in zip(t_s, force_n, sigma_n, strict=True):
            device.advance_to(t)
            cmd = mapper.update(ForceSample(float(f), float(s), float(t)), t_issued_s=float(t))
            device.render(cmd)
            modes.append(cmd.mode)
            if not args.quiet:
                shown = (
                    "High/Unknown"
                    if cmd.force_display_n is None
                    else (f"{cmd.force_display_n:5.2f} N")
                )
                print(
                    f"t={t:5.2f} s  F={f:5.2f} N  {cmd.band.value:7s} {cmd.mode.value:7s} "
                    f"u={cmd.amplitude:5.3f}  shown: {shown}"
                )
        device.advance_to(t_s[-1] + 0.5)
    log = device.log()
    n_warn = sum(m is Mode.WARNING for m in modes)
    print(
        f"{len(modes)} estimates, {n_warn} warnings; device ticks {log.t_s.size} at "
        f"{config.device.servo_rate_hz:g} Hz, peak force {np.abs(log.force_n).max():.2f} N, "
        f"vibration on in {int((log.vibration > 0).sum())} ticks"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
