"""Master-to-slave mapping: SpaceMouse deflections -> tool-tip and camera targets.

A SpaceMouse is a rate device: its deflection commands a velocity, integrated each control
tick into the targets. Per master and tick (pure steps, each a function below):

1. dead zone: d -> sign(d) * max(|d| - dead_zone, 0) / (1 - dead_zone) (rescaled, so a full
   deflection still gives full speed; pyspacemouse has none of its own);
2. sensitivity: the result times `sensitivity`;
3. velocity limits (documented bounds, applied to the norm): tool-tip speed <=
   `tip_speed_max_m_per_s` (6 mm/s: indentation and traction are quasi-static, and the
   tissue must be ramped, never stepped), camera angular rate <=
   `angular_rate_max_rad_per_s` (0.35 rad/s = 20 deg/s), instrument roll rate <=
   `roll_rate_max_rad_per_s`, camera insertion <= `camera_depth_speed_max_m_per_s`;
4. motion in the camera frame: translation (x right, y away, z up on the device) moves the
   tip along the image's right, up and toward-the-lens axes, wherever the camera looks;
5. buttons (rising edges): `mode` cycles the slave this master drives through its
   `modes` (left instrument, right instrument, camera); `gripper` toggles the jaw of the
   instrument it drives (open to `jaw_open_rad`, closed to 0, at `jaw_rate_rad_per_s`);
   `clutch` held: the master's motion is ignored (re-centre the hand without moving);
6. camera mode: roll / pitch / yaw rotate the view about the camera's x / y / z axes (tilt,
   pan, roll about the optical axis), z inserts (down) or withdraws (up) the endoscope; the
   tip targets are world points, so the tips stay put while the camera moves.

The mapped targets are a request; teleop.clamp makes them reachable and safe, and the mapper
then continues from what was accepted (`accept`), so a clamp never winds up.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from teleop.errors import ConfigError, UnknownChoice
from teleop.masters.base import MasterState
from teleop.masters.scripted import DEFAULT_BUTTONS
from teleop.targets import SlaveTargets, rotation_from_axis_angle

__all__ = ["SLAVES", "MappingConfig", "MappingStep", "MasterMapper", "apply_dead_zone"]

SLAVES = ("left", "right", "camera")
"""What a master can drive: the left instrument, the right instrument or the camera."""


@dataclass(frozen=True)
class MappingConfig:
    """The mapping's parameters (see the module docstring for the laws; SI units)."""

    dead_zone: float = 0.08
    sensitivity: float = 1.0
    tip_speed_max_m_per_s: float = 0.006
    angular_rate_max_rad_per_s: float = 0.35
    roll_rate_max_rad_per_s: float = 1.0
    camera_depth_speed_max_m_per_s: float = 0.005
    jaw_open_rad: float = 0.5
    jaw_rate_rad_per_s: float = 1.0
    button_names: tuple[str, ...] = DEFAULT_BUTTONS
    clutch_button: str = "clutch"
    gripper_button: str = "gripper"
    mode_button: str = "mode"
    modes: Mapping[str, tuple[str, ...]] = field(
        default_factory=lambda: {"left": ("left", "camera"), "right": ("right", "camera")}
    )
    """Per master, the slaves its mode button cycles through (the first is where it starts)."""
    camera_frame: bool = True
    """False: translations are in the world frame (for tests and benches)."""

    def __post_init__(self) -> None:
        if not isinstance(self.modes, Mapping):
            raise ConfigError("modes", self.modes, "a table of master -> list of slaves")
        object.__setattr__(self, "modes", {str(k): tuple(v) for k, v in self.modes.items()})
        object.__setattr__(self, "button_names", tuple(self.button_names))

        def num(name: str, lo: float, hi: float, lo_open: bool = True) -> None:
            v = getattr(self, name)
            ok = isinstance(v, int | float) and math.isfinite(v)
            ok = ok and (lo < v if lo_open else lo <= v) and v <= hi
            if not ok:
                bracket = "(" if lo_open else "["
                raise ConfigError(name, v, f"in {bracket}{lo:g}, {hi:g}]")

        num("dead_zone", 0.0, 0.5, lo_open=False)
        num("sensitivity", 0.0, 10.0)
        num("tip_speed_max_m_per_s", 0.0, 0.05)
        num("angular_rate_max_rad_per_s", 0.0, 2.0)
        num("roll_rate_max_rad_per_s", 0.0, 5.0)
        num("camera_depth_speed_max_m_per_s", 0.0, 0.05)
        num("jaw_open_rad", 0.0, math.radians(35.0))
        num("jaw_rate_rad_per_s", 0.0, 20.0)
        for role in ("clutch_button", "gripper_button", "mode_button"):
            if getattr(self, role) not in self.button_names:
                raise UnknownChoice(role, getattr(self, role), self.button_names)
        for master, slaves in self.modes.items():
            if not slaves:
                raise ConfigError(f"modes.{master}", slaves, f"one or more of {list(SLAVES)}")
            for s in slaves:
                if s not in SLAVES:
                    raise UnknownChoice(f"mode of master {master!r}", s, SLAVES)


def apply_dead_zone(d: np.ndarray, dead_zone: float) -> np.ndarray:
    """Dead zone with rescaling (law 1): 0 inside, full speed at full deflection."""
    a = np.abs(d)
    return np.sign(d) * np.maximum(a - dead_zone, 0.0) / (1.0 - dead_zone)


def _limit(v: np.ndarray, vmax: float) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v * (vmax / n) if n > vmax else v


class MappingStep:
    """The mapper's output for one tick: the requested targets and what happened."""

    __slots__ = ("events", "modes", "targets")

    def __init__(self, targets: SlaveTargets, modes: dict[str, str], events: list[str]):
        self.targets, self.modes, self.events = targets, modes, events


class MasterMapper:
    """Integrates master deflections into slave targets (stateful; see the module docstring).

    `frame_of(view_dir_w, view_roll_rad)` gives the camera's world rotation for a view (the
    RCM IK's platform pose: the platform's -z is the optical axis).
    """

    def __init__(
        self,
        config: MappingConfig,
        start: SlaveTargets,
        frame_of: Callable[[np.ndarray, float], np.ndarray],
    ) -> None:
        self.config = config
        self.frame_of = frame_of
        self.targets = start
        self.modes = {m: slaves[0] for m, slaves in config.modes.items()}
        self.closed = {"left": start.jaw_rad[0] <= 0.0, "right": start.jaw_rad[1] <= 0.0}
        self._jaw_goal = {
            s: (0.0 if self.closed[s] else config.jaw_open_rad) for s in ("left", "right")
        }
        self._prev_buttons: dict[str, tuple[int, ...]] = {}
        names = config.button_names
        self._b_clutch = names.index(config.clutch_button)
        self._b_grip = names.index(config.gripper_button)
        self._b_mode = names.index(config.mode_button)

    def accept(self, targets: SlaveTargets) -> None:
        """Continue from the targets the clamp accepted."""
        self.targets = targets

    def _edges(self, master: str, state: MasterState) -> tuple[bool, bool, bool]:
        prev = self._prev_buttons.get(master, (0,) * len(state.buttons))
        self._prev_buttons[master] = state.buttons

        def pressed(i: int) -> bool:
            return i < len(state.buttons) and bool(state.buttons[i])

        def rising(i: int) -> bool:
            return pressed(i) and not (i < len(prev) and prev[i])

        return pressed(self._b_clutch), rising(self._b_grip), rising(self._b_mode)

    def step(self, states: Mapping[str, MasterState], dt_s: float) -> MappingStep:
        """One control tick of dt_s [s]: every master's state -> the requested targets."""
        cfg = self.config
        t = self.targets
        tips = {"left": np.array(t.tip_left_w), "right": np.array(t.tip_right_w)}
        roll = {"left": t.roll_rad[0], "right": t.roll_rad[1]}
        R = self.frame_of(np.asarray(t.view_dir_w), t.view_roll_rad)
        depth = t.camera_depth_m
        events: list[str] = []
        for master, state in states.items():
            if master not in self.modes:
                raise UnknownChoice("master", master, list(self.modes))
            clutch, grip, mode = self._edges(master, state)
            if mode:
                slaves = cfg.modes[master]
                old = self.modes[master]
                self.modes[master] = slaves[(slaves.index(old) + 1) % len(slaves)]
                events.append(f"mode:{master}:{old}->{self.modes[master]}")
            slave = self.modes[master]
            if grip and slave != "camera":
                self.closed[slave] = not self.closed[slave]
                self._jaw_goal[slave] = 0.0 if self.closed[slave] else cfg.jaw_open_rad
                events.append(f"gripper:{slave}:{'close' if self.closed[slave] else 'open'}")
            if clutch:
                continue
            lin = apply_dead_zone(np.array(state.translation), cfg.dead_zone) * cfg.sensitivity
            rot = apply_dead_zone(np.array(state.rotation), cfg.dead_zone) * cfg.sensitivity
            if slave == "camera":
                w = _limit(rot * cfg.angular_rate_max_rad_per_s, cfg.angular_rate_max_rad_per_s)
                R = R @ rotation_from_axis_angle(w * dt_s)
                vz = max(-1.0, min(1.0, float(lin[2]))) * cfg.camera_depth_speed_max_m_per_s
                depth -= vz * dt_s  # device z down (negative) inserts the endoscope deeper
                continue
            v = _limit(lin * cfg.tip_speed_max_m_per_s, cfg.tip_speed_max_m_per_s)
            if cfg.camera_frame:
                v = R @ v
            tips[slave] = tips[slave] + v * dt_s
            rr = max(-1.0, min(1.0, rot[2])) * cfg.roll_rate_max_rad_per_s
            roll[slave] += rr * dt_s
        jaw = []
        for k, side in enumerate(("left", "right")):
            cur, goal = t.jaw_rad[k], self._jaw_goal[side]
            stepmax = cfg.jaw_rate_rad_per_s * dt_s
            jaw.append(cur + max(-stepmax, min(stepmax, goal - cur)))
        view_dir = -R[:, 2]
        R0 = self.frame_of(view_dir, 0.0)
        view_roll = math.atan2(float(R[:, 0] @ R0[:, 1]), float(R[:, 0] @ R0[:, 0]))
        requested = SlaveTargets(
            tuple(float(x) for x in tips["left"]),
            tuple(float(x) for x in tips["right"]),
            tuple(float(x) for x in view_dir),
            view_roll,
            float(depth),
            (float(roll["left"]), float(roll["right"])),
            (float(jaw[0]), float(jaw[1])),
        )
        return MappingStep(requested, dict(self.modes), events)
