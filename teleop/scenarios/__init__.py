"""Scenario files (TOML, shipped as package data) and their loader."""

from teleop.scenarios.scenario import (
    LoopSettings,
    MasterScript,
    Scenario,
    StartPose,
    available_scenarios,
    load_scenario,
)

__all__ = [
    "LoopSettings",
    "MasterScript",
    "Scenario",
    "StartPose",
    "available_scenarios",
    "load_scenario",
]
