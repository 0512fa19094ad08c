"""A trainee's session: one or more scenarios played by a scripted trainee, each scored.

`run_session` checks every input first (scenarios, profile, estimator, checkpoint, --out),
then runs each scenario (teleop.run with the trainee's hands; `slack_s` of extra time so a
cautious trainee can finish), scores it (teleop.session.scoring) and writes into --out: one
folder per scenario (the run's trace.csv, estimates.csv, PNGs, summary.json), scores.png,
report.html (one page, images inlined: opens without a server) and report.json last. A
session into a folder that holds an earlier session's report removes that report before its
first run, so a session that fails part way never leaves a report of other runs beside its own.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import NamedTuple

from teleop.errors import ConfigError
from teleop.outputs import OutputDir
from teleop.run import check_run_options, clean_json, run_scenario
from teleop.scenarios.scenario import Scenario, load_scenario
from teleop.session.profiles import TraineeHand, load_profile, trainee_masters
from teleop.session.report import write_report
from teleop.session.scoring import SCORE_FORMULA, ScenarioScore, score_run

__all__ = ["REPORT_FILES", "SessionReport", "run_session"]

REPORT_FILES = ("report.json", "report.html", "scores.png")
"""The session's own files beside its run folders (written last, after every run)."""


class SessionReport(NamedTuple):
    trainee: str
    estimator: str
    seed: int
    scores: list[ScenarioScore]
    summaries: list[dict]

    @property
    def score(self) -> float:
        """The session's score: the mean of its scenarios' [0-100]."""
        return sum(s.score for s in self.scores) / len(self.scores)

    def to_json(self) -> dict:
        return clean_json(
            {
                "trainee": self.trainee,
                "estimator": self.estimator,
                "seed": self.seed,
                "score": self.score,
                "score_formula": SCORE_FORMULA,
                "session_score": "mean of the scenario scores",
                "scenarios": [s._asdict() for s in self.scores],
                "runs": self.summaries,
            }
        )


def run_session(
    scenarios: Sequence[str | Scenario],
    trainee: str,
    *,
    estimator: str = "cnn",
    seed: int = 0,
    model: str | os.PathLike | None = None,
    out: str | os.PathLike | None = None,
    seconds: float | None = None,
    slack_s: float = 3.0,
) -> SessionReport:
    """Play and score each scenario (see the module docstring)."""
    profile = load_profile(trainee)
    loaded = [s if isinstance(s, Scenario) else load_scenario(s) for s in scenarios]
    names = [sc.name for sc in loaded]
    if len(set(names)) != len(names):  # each run's folder is named by its scenario
        raise ConfigError("scenarios", names, "scenarios of distinct names")
    check_run_options(estimator, seed, seconds, model)
    od = OutputDir(out).check() if out is not None else None  # made when written
    if od is not None:  # a report is of the runs beside it: an earlier one goes before any run
        for name in REPORT_FILES:
            (od.path / name).unlink(missing_ok=True)
    scores, summaries = [], []
    for sc in loaded:
        hands: list[TraineeHand] = []
        length = sc.duration_s + slack_s if seconds is None else seconds
        rep = run_scenario(
            sc,
            estimator=estimator,
            seed=seed,
            seconds=length,
            model=model,
            out=None if od is None else od.path / sc.name,
            html=None if od is None else od.path / sc.name / "replay.html",
            masters=trainee_masters(profile, hands),
            trainee=profile.name,
        )
        done = [h.completed_s for h in hands]
        completion = None if any(d is None for d in done) else max(done, default=0.0)
        hc = rep.summary
        scores.append(
            score_run(
                sc.name,
                rep.result.rows,
                hc,
                completion_s=completion,
                script_s=sc.script_s,
                slack_s=max(length - sc.script_s, 0.0),
                green_max_n=3.0 if "green_max_n" not in hc else hc["green_max_n"],
                red_min_n=4.5 if "red_min_n" not in hc else hc["red_min_n"],
            )
        )
        summaries.append(rep.summary)
    report = SessionReport(profile.name, estimator, seed, scores, summaries)
    if od is not None:
        try:
            od.prepare()
            write_report(od, report)
            od.write_json("report.json", report.to_json())
        except BaseException:
            od.discard()
            raise
    return report
