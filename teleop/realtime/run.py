"""`silsim run --realtime`: one scenario on the live loop, with the lockstep run's outputs.

The same scenario, estimator and seed as `silsim run`, but paced on the wall clock by the
real-time workers (teleop.realtime.runner). With --out DIR it writes what a lockstep run
writes (trace.csv, estimates.csv, the PNGs, summary.json last) with the trace and estimates
in simulated time; summary.json adds a `realtime` object: the run's end cause, latency and
stage timings, frame counts, rates, the declared time dilation (`held_real_time` false when
the machine could not hold real time) and the events (dilation declared, watchdog, device).
The loop's modelled latency (`latency_s`) is replaced by the measured median.
"""

from __future__ import annotations

import os
from typing import Any, NamedTuple

from teleop.metrics import summarize
from teleop.outputs import OutputDir
from teleop.realtime.config import RealtimeConfig
from teleop.realtime.events import EventLog
from teleop.realtime.result import RealtimeResult, clean
from teleop.realtime.session import RealtimeSession
from teleop.run import check_model
from teleop.trace import ESTIMATE_COLUMNS, TRACE_COLUMNS

__all__ = ["RealtimeReport", "run_realtime"]


class RealtimeReport(NamedTuple):
    summary: dict[str, Any]
    result: RealtimeResult


def run_realtime(
    scenario: str,
    *,
    estimator: str = "cnn",
    seed: int = 0,
    seconds: float | None = None,
    model: str | os.PathLike | None = None,
    out: str | os.PathLike | None = None,
    config: RealtimeConfig | None = None,
    events: EventLog | None = None,
) -> RealtimeReport:
    """Run `scenario` live for its duration (or `seconds` simulated) and summarise it."""
    check_model(model)
    od = OutputDir(out).check() if out is not None else None  # made when written
    events = events or EventLog.to_stderr(prefix="silsim run --realtime")
    with RealtimeSession(
        scenario,
        estimator=estimator,
        seed=seed,
        sim_s=seconds,
        model=model,
        config=config,
        trace=True,
        events=events,
    ) as session:
        result = session.run()
    loop, sc = session.loop, session.scenario
    hc = loop.haptic_config
    rt = result.to_json()
    period = sc.loop.estimate_every / loop.sim.config.frame_rate_hz
    median_s = (rt["latency"]["median_ms"] or 0.0) / 1e3
    latency_sim_s = median_s / max(result.dilation, 1.0)
    rows, estimates = loop.rows, loop.estimates
    figures = (
        summarize(
            rows,
            estimates,
            red_min_n=hc.red_min_n,
            inference_period_s=period,
            latency_s=latency_sim_s,
        )
        if rows
        else {}
    )
    summary = clean(
        {
            "scenario": sc.name,
            "scenario_source": sc.source,
            "seed": seed,
            "estimator": estimator,
            "model": str(getattr(session.estimator, "checkpoint", "")) or None,
            "mode": "realtime",
            "sim_s": result.sim_s,
            "wall_s": result.wall_s,
            "real_time_factor": result.real_time_factor,
            **figures,
            "frames_rendered": result.frames.captured,
            "inference_period_s": period,
            "latency_s": latency_sim_s,
            "script_s": sc.script_s,
            "realtime": rt,
        }
    )
    if od is not None:
        try:
            od.prepare()
            od.write_csv("trace.csv", TRACE_COLUMNS, rows)
            od.write_csv("estimates.csv", ESTIMATE_COLUMNS, estimates)
            if rows:
                from teleop.plots import write_plots

                summary["plots"] = write_plots(
                    od, rows, title=f"{sc.name} (real time)", green_max_n=hc.green_max_n,
                    red_min_n=hc.red_min_n,
                )  # fmt: skip
            od.write_json("summary.json", summary)
        except BaseException:
            od.discard()
            raise
    return RealtimeReport(summary, result)
