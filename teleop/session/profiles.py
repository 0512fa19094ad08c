"""Scripted trainee profiles (teleop/session/trainees.toml) and the hand that plays them.

A `TraineeHand` wraps a scenario's scripted SpaceMouse: it scales the script's translations
(`depth_scale`), shakes with the profile's tremor and noise, and, if the profile reacts to
warnings, backs off when the console warns about the instrument it drives (after
`reaction_time_s`: `retreat_deflection` toward the lens for `retreat_s`, the script paused
meanwhile, then no deeper push until the script's next segment) and eases pressing by
`yellow_caution` while the shown band is Yellow. `completed_s` is when its script ended.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields
from importlib import resources

from teleop.errors import ConfigError, ScenarioFormatError, UnknownChoice
from teleop.masters.base import Master, MasterState
from teleop.masters.scripted import HandNoise, ScriptedSpaceMouse
from teleop.scenarios.scenario import Scenario

__all__ = ["TraineeHand", "TraineeProfile", "available_profiles", "load_profile", "trainee_masters"]


@dataclass(frozen=True)
class TraineeProfile:
    """One trainee (see teleop/session/trainees.toml for the meaning of each field)."""

    name: str
    description: str = ""
    depth_scale: float = 1.0
    tremor_amplitude: float = 0.0
    tremor_frequency_hz: float = 9.0
    noise_std: float = 0.0
    reacts_to_warning: bool = False
    reaction_time_s: float = 0.25
    retreat_deflection: float = 0.6
    retreat_s: float = 0.6
    yellow_caution: float = 1.0

    def __post_init__(self) -> None:
        for name, lo, hi in (
            ("depth_scale", 0.1, 3.0),
            ("reaction_time_s", 0.0, 5.0),
            ("retreat_deflection", 0.0, 1.0),
            ("retreat_s", 0.0, 5.0),
            ("yellow_caution", 0.0, 1.0),
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, int | float) and lo <= v <= hi):
                raise ConfigError(f"{self.name}.{name}", v, f"in [{lo:g}, {hi:g}]")
        if not isinstance(self.reacts_to_warning, bool):
            raise ConfigError(
                f"{self.name}.reacts_to_warning", self.reacts_to_warning, "true/false"
            )
        self.noise  # noqa: B018 (validates the noise fields)

    @property
    def noise(self) -> HandNoise:
        return HandNoise(self.tremor_amplitude, self.tremor_frequency_hz, self.noise_std)


def _table() -> dict:
    text = resources.files("teleop.session").joinpath("trainees.toml").read_text("utf-8")
    return tomllib.loads(text)


def available_profiles() -> list[str]:
    """Names of the shipped trainee profiles."""
    return sorted(_table())


def load_profile(name: str) -> TraineeProfile:
    """A shipped trainee profile by name (UnknownChoice lists the valid ones)."""
    table = _table()
    if name not in table:
        raise UnknownChoice("trainee profile", name, sorted(table))
    valid = [f.name for f in fields(TraineeProfile) if f.name != "name"]
    for key in table[name]:
        if key not in valid:
            raise ScenarioFormatError("trainees.toml", f"{name}.{key}", "unknown key", valid)
    return TraineeProfile(name=name, **table[name])


class TraineeHand(Master):
    """A scripted SpaceMouse played by a trainee (see the module docstring)."""

    def __init__(self, inner: ScriptedSpaceMouse, profile: TraineeProfile) -> None:
        super().__init__(inner.name)
        self.inner, self.profile = inner, profile
        self._tau = 0.0
        self._t_prev: float | None = None
        self._warned_since: float | None = None
        self._retreat_until = -math.inf
        self._hold_segment: int | None = None
        self._yellow = False
        self.completed_s: float | None = None

    def _open(self) -> None:
        self.inner.connect()

    def _close(self) -> None:
        self.inner.disconnect()

    def _read(self, t_s: float) -> MasterState:
        p = self.profile
        dt = 0.0 if self._t_prev is None else max(t_s - self._t_prev, 0.0)
        self._t_prev = t_s
        retreating = t_s < self._retreat_until
        if not retreating:
            self._tau += dt
        if self.completed_s is None and self._tau >= self.inner.duration_s:
            self.completed_s = t_s
        s = self.inner.read(self._tau)
        seg = self.inner.segment_at(self._tau)
        if self._hold_segment is not None and seg != self._hold_segment:
            self._hold_segment = None

        def clip(v: float) -> float:
            return max(-1.0, min(1.0, v))

        x, y, z = (clip(v * p.depth_scale) for v in s.translation)
        if z < 0.0 and self._yellow:
            z *= p.yellow_caution
        if retreating:
            x, y, z = 0.0, 0.0, p.retreat_deflection
        elif self._hold_segment is not None:
            z = max(z, 0.0)
        return s._replace(x=x, y=y, z=z)

    def feedback(self, cues: object) -> None:
        p = self.profile
        warning = bool(getattr(cues, "warning", False))
        t = float(getattr(cues, "t_s", 0.0))
        self._yellow = getattr(cues, "band", "") == "yellow"
        if getattr(cues, "slave", "camera") == "camera" or not p.reacts_to_warning:
            return
        if not warning:
            self._warned_since = None
            return
        if self._warned_since is None:
            self._warned_since = t
        if t - self._warned_since >= p.reaction_time_s and t >= self._retreat_until:
            if self._hold_segment is None:
                self._retreat_until = t + p.retreat_s
                self._hold_segment = self.inner.segment_at(self._tau)


def trainee_masters(profile: TraineeProfile, hands: list[TraineeHand]):
    """A master factory for the loop: each scenario master played by the trainee (the hands
    are appended to `hands`, so the caller can read their completion times)."""

    def build(scenario: Scenario, seed: int) -> list[Master]:
        out: list[Master] = []
        for m in scenario.masters:
            inner = ScriptedSpaceMouse(
                m.name,
                m.segments,
                rate_hz=m.rate_hz,
                button_names=scenario.mapping.button_names,
                noise=profile.noise,
                seed=seed,
            )
            hand = TraineeHand(inner, profile)
            hands.append(hand)
            out.append(hand)
        return out

    return build
