"""A virtual Force Dimension Omega 7, stepped in simulated time (deterministic).

Envelope (Omega7Config, published CHAI3D specs): 12 N translation, 8 N gripper, 0.075 m
workspace radius, 30 deg gripper; 3 active translations, 3 passive rotations (the handle
reports them, no torque is rendered) and 1 active gripper.

Servo: ticks at t_k = k / servo_rate_hz (k = 1, 2, ...). At each tick the device renders the
latest command (zero-order hold between vision updates): the commanded force plus the
vibration (pattern amplitude * force_max_n along +z), saturated to the force ball of radius
force_max_n (direction kept), then approached from the previous rendered force by a change
of norm at most slew_rate_n_per_s / servo_rate_hz (so it stays inside the ball). The gripper
force is clipped to +-gripper_force_max_n and slew-limited the same way (by
gripper_slew_rate_n_per_s). Every tick is recorded.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from haptics.bands import as_float
from haptics.config import Omega7Config
from haptics.device import DeviceState, HapticDevice, as_scalar, as_vector
from haptics.errors import DeviceCommandError, SimTimeError
from haptics.warning import PulseTrain

__all__ = ["RenderLog", "VirtualOmega7"]

MAX_ADVANCE_S = 60.0
"""The longest jump of `advance_to` [s]: the loop advances the device by one haptic period."""

ACTIVE_TRANSLATIONS = 3
PASSIVE_ROTATIONS = 3
ACTIVE_GRIPPER = 1


class RenderLog(NamedTuple):
    """What the servo rendered, one row per tick: t_s (n,) [s], force_n (n, 3) [N],
    gripper_force_n (n,) [N], vibration (n,) [-] (pattern amplitude at the tick)."""

    t_s: NDArray[np.float64]
    force_n: NDArray[np.float64]
    gripper_force_n: NDArray[np.float64]
    vibration: NDArray[np.float64]


def _slew(
    previous: NDArray[np.float64], target: NDArray[np.float64], max_step: float
) -> NDArray[np.float64]:
    delta = target - previous
    norm = float(np.linalg.norm(delta))
    if norm <= max_step:
        return target.copy()
    return previous + delta * (max_step / norm)


class VirtualOmega7(HapticDevice):
    """The simulated Omega 7: call step(dt_s) / advance_to(t_s) to run its servo loop."""

    def __init__(self, config: Omega7Config | None = None, *, n_buttons: int = 1) -> None:
        super().__init__()
        self.config = config or Omega7Config()
        self.force_max_n = self.config.force_max_n
        self.gripper_force_max_n = self.config.gripper_force_max_n
        self._T_base_handle = np.eye(4)
        self._gripper_angle_rad = 0.0
        self._buttons = (False,) * n_buttons
        self._reset_outputs()

    def _reset_outputs(self) -> None:
        self._t_s = 0.0
        self._tick = 0
        self._cmd_force = np.zeros(3)
        self._cmd_gripper = 0.0
        self._rendered = np.zeros(3)
        self._rendered_gripper = 0.0
        self._pattern: PulseTrain | None = None
        self._pattern_start_s = 0.0
        self._log: list[tuple[float, float, float, float, float, float]] = []

    # the simulated hand ------------------------------------------------------------------
    def set_handle(
        self,
        position_m: ArrayLike,
        rotation: ArrayLike | None = None,
        gripper_angle_rad: float | None = None,
        buttons: tuple[bool, ...] | None = None,
    ) -> None:
        """Place the simulated hand: position (3,) [m] (clamped to the workspace sphere),
        rotation (3x3, the passive wrist), gripper angle [rad] (clamped to [0, max])."""
        p = as_vector("position_m", position_m, 3, "m")
        r = float(np.linalg.norm(p))
        if r > self.config.workspace_radius_m:
            p = p * (self.config.workspace_radius_m / r)
        T = self._T_base_handle.copy()
        T[:3, 3] = p
        if rotation is not None:
            R = as_vector("rotation", np.ravel(rotation), 9, "-").reshape(3, 3)
            if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or not np.linalg.det(R) > 0:
                raise DeviceCommandError("rotation", rotation, "a 3x3 rotation matrix")
            T[:3, :3] = R
        self._T_base_handle = T
        if gripper_angle_rad is not None:
            g = as_scalar("gripper_angle_rad", gripper_angle_rad, "rad")
            self._gripper_angle_rad = min(max(g, 0.0), self.config.gripper_angle_max_rad)
        if buttons is not None:
            if len(buttons) != len(self._buttons):
                raise DeviceCommandError("buttons", buttons, f"{len(self._buttons)} flags")
            self._buttons = tuple(bool(b) for b in buttons)

    # simulated time ----------------------------------------------------------------------
    @property
    def t_s(self) -> float:
        """The device clock [s] (0 at connect())."""
        return self._t_s

    def step(self, dt_s: float) -> None:
        """Run the servo for dt_s [s] of simulated time."""
        self.advance_to(self._t_s + as_float(dt_s))

    def advance_to(self, t_s: float) -> None:
        """Run every servo tick up to and including t_s [s]."""
        self._require("advance_to")
        t_s = as_float(t_s)
        if not math.isfinite(t_s) or t_s < self._t_s:
            raise SimTimeError(t_s, self._t_s)
        if t_s - self._t_s > MAX_ADVANCE_S:  # each servo tick is run: a jump of days never ends
            raise DeviceCommandError(
                "t_s", t_s, f"at most {MAX_ADVANCE_S:g} s past the device clock ({self._t_s:g} s)"
            )
        period_s = 1.0 / self.config.servo_rate_hz
        # ticks whose time is within 1e-9 s of t_s count as due (float round-off)
        last = math.floor(t_s * self.config.servo_rate_hz + 1e-9)
        for k in range(self._tick + 1, last + 1):
            self._servo_tick(k * period_s, period_s)
        self._tick = max(self._tick, last)
        self._t_s = t_s

    def _servo_tick(self, t_s: float, period_s: float) -> None:
        cfg = self.config
        vib = 0.0
        if self._pattern is not None:
            vib = self._pattern.amplitude_at(t_s, self._pattern_start_s)
        target = self._cmd_force + np.array([0.0, 0.0, vib * cfg.force_max_n])
        norm = float(np.linalg.norm(target))
        if norm > cfg.force_max_n:
            target = target * (cfg.force_max_n / norm)
        self._rendered = _slew(self._rendered, target, cfg.slew_rate_n_per_s * period_s)
        g_target = min(max(self._cmd_gripper, -cfg.gripper_force_max_n), cfg.gripper_force_max_n)
        g_step = cfg.gripper_slew_rate_n_per_s * period_s
        self._rendered_gripper += min(max(g_target - self._rendered_gripper, -g_step), g_step)
        self._log.append((t_s, *self._rendered, self._rendered_gripper, vib))

    def log(self) -> RenderLog:
        """Everything the servo rendered since connect()."""
        a = np.array(self._log, dtype=float).reshape(-1, 6)
        return RenderLog(a[:, 0], a[:, 1:4], a[:, 4], a[:, 5])

    @property
    def rendered_force_n(self) -> NDArray[np.float64]:
        """The translational force [N] rendered at the last tick."""
        return self._rendered.copy()

    # HapticDevice hooks ------------------------------------------------------------------
    def _open(self) -> None:
        self._reset_outputs()

    def _close(self) -> None:
        pass

    def _read_state(self) -> DeviceState:
        return DeviceState(self._T_base_handle.copy(), self._gripper_angle_rad, self._buttons)

    def _send_force(self, force_n: NDArray[np.float64], gripper_force_n: float) -> None:
        self._cmd_force = force_n.copy()
        self._cmd_gripper = gripper_force_n

    def _vibrate(self, pattern: PulseTrain | None) -> None:
        if pattern != self._pattern:  # the same pattern again keeps its phase
            self._pattern = pattern
            self._pattern_start_s = self._t_s
