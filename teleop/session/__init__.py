"""Surgeon-training sessions: scripted trainee profiles, scoring, the report."""

from teleop.session.profiles import (
    TraineeHand,
    TraineeProfile,
    available_profiles,
    load_profile,
    trainee_masters,
)
from teleop.session.scoring import SCORE_FORMULA, ScenarioScore, score_run
from teleop.session.session import SessionReport, run_session

__all__ = [
    "SCORE_FORMULA",
    "ScenarioScore",
    "SessionReport",
    "TraineeHand",
    "TraineeProfile",
    "available_profiles",
    "load_profile",
    "run_session",
    "score_run",
    "trainee_masters",
]
