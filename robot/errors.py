"""Errors of the robot package: one root, specific subclasses that keep the offending data.

Configuration errors: `ConfigError(field, value, valid)` (valid: the valid range as text, or
the valid choices), as in every silsim package. InvalidGeometry, InvalidArgument and
InvalidSimOption are its subclasses (kept so `except InvalidSimOption` still works); catch
ConfigError for all three.
"""

from __future__ import annotations

from collections.abc import Iterable


class RobotError(Exception):
    """Root of every error the robot package raises for bad input or an impossible request."""

    def __reduce__(self):
        # rebuilt as it is, not by calling __init__ with the message: a process pool's worker
        # (silsim sweep) pickles its error back to the parent, and the subclasses' __init__
        # take the offending data, not the message
        return (type(self).__new__, (type(self),), {**self.__dict__, "args": self.args})


class ConfigError(RobotError):
    """A configuration field, option or argument holds an invalid value: `field`, `value`, and
    `valid` (the valid range as text, or the list of valid choices)."""

    def __init__(self, field: str, value: object, valid: object) -> None:
        if isinstance(valid, (set, frozenset, list, tuple)):
            valid = list(valid)
        self.field, self.value, self.valid = field, value, valid
        shown = ", ".join(map(str, valid)) if isinstance(valid, list) else valid
        super().__init__(f"{field}={value!r} is invalid; valid: {shown}")


# --- kinematics (model, loop closures, IK) -------------------------------------------------


class InvalidGeometry(ConfigError):
    """A geometry or config field is out of range (`reason`: what is valid)."""

    def __init__(self, field: str, value: object, reason: str) -> None:
        super().__init__(field, value, reason)
        self.reason = reason


class InvalidArgument(ConfigError):
    """A command-line or call argument is out of range (`argument` is the field)."""

    def __init__(self, argument: str, value: object, reason: str) -> None:
        super().__init__(argument, value, reason)
        self.argument, self.reason = argument, reason


class MalformedUrdf(RobotError):
    """The URDF (or the loop-closure file) cannot be read or does not describe the robot."""

    def __init__(self, path: str, reason: str) -> None:
        self.path, self.reason = path, reason
        super().__init__(f"{path}: {reason}")


class FrameNotFound(RobotError):
    """A frame name is not in the model; `where` names what asked for it (a file, a closure)
    when that is not the caller."""

    def __init__(self, name: str, available: Iterable[str], where: str = "") -> None:
        self.name, self.available, self.where = name, sorted(available), where
        shown = ", ".join(self.available[:40]) + (" ..." if len(self.available) > 40 else "")
        prefix = f"{where}: " if where else ""
        super().__init__(f"{prefix}frame {name!r} not found; available: {shown}")


class NonFiniteInput(RobotError):
    """An input array holds NaN or inf."""

    def __init__(self, argument: str, value: object) -> None:
        self.argument, self.value = argument, value
        super().__init__(f"{argument} must be finite, got {value!r}")


class InvalidShape(RobotError):
    """An input array has the wrong shape."""

    def __init__(self, argument: str, shape: tuple[int, ...], expected: tuple[int, ...]) -> None:
        self.argument, self.shape, self.expected = argument, shape, expected
        super().__init__(f"{argument} has shape {shape}, expected {expected}")


class JointLimitExceeded(RobotError):
    """A solution needs a joint beyond its limit; `excess` says by how much [rad or m]."""

    def __init__(self, joint: str, value: float, lower: float, upper: float) -> None:
        self.joint, self.value, self.lower, self.upper = joint, float(value), lower, upper
        self.limit = upper if value > upper else lower
        self.excess = abs(self.value - self.limit)
        super().__init__(
            f"joint {joint!r} needs {self.value:.6g}, outside [{lower:.6g}, "
            f"{upper:.6g}] by {self.excess:.6g} (rad for revolute, m for prismatic)"
        )


class TargetOutOfWorkspace(RobotError):
    """A target lies outside the documented workspace or the robot's reach; `excess` says by
    how much, in `unit`."""

    def __init__(
        self, target: str, value: object, reason: str, excess: float, unit: str = "m"
    ) -> None:
        self.target, self.value, self.reason = target, value, reason
        self.excess, self.unit = float(excess), unit
        super().__init__(
            f"{target}={value!r} is out of the workspace: {reason} (by {self.excess:.6g} {unit})"
        )


class SingularConfiguration(RobotError):
    """The platform Jacobian is (near) singular: condition number above the stated bound."""

    def __init__(self, what: str, condition_number: float, limit: float) -> None:
        self.what, self.condition_number, self.limit = what, condition_number, limit
        super().__init__(
            f"{what} is near-singular: condition number {condition_number:.4g} > {limit:.4g}"
        )


class ConvergenceFailure(RobotError):
    """An iterative solve (loop-closure projection, forward kinematics) did not converge."""

    def __init__(self, what: str, residual: float, tolerance: float, iterations: int) -> None:
        self.what, self.residual, self.tolerance, self.iterations = (
            what,
            residual,
            tolerance,
            iterations,
        )
        super().__init__(
            f"{what} did not converge: residual {residual:.3g} > {tolerance:.3g} "
            f"after {iterations} iterations"
        )


class ShaftCollision(RobotError):
    """Two shafts (the endoscope and an instrument, or the two instruments) would pass within
    `required_m` of each other: `pair` names them, `distance_m` is their surface-to-surface gap
    [m] (< 0: they overlap)."""

    def __init__(
        self,
        pair: str,
        distance_m: float,
        required_m: float = 0.0,
        pairs: Iterable[str] = ("camera_left", "camera_right", "left_right"),
    ) -> None:
        self.pair, self.distance_m, self.required_m = pair, float(distance_m), float(required_m)
        self.pairs = tuple(pairs)
        super().__init__(
            f"shafts {pair!r} collide: gap {self.distance_m * 1e3:.3f} mm < required "
            f"{self.required_m * 1e3:.3f} mm (pairs: {', '.join(self.pairs)})"
        )


# --- end of kinematics errors ----------------------------------------------------------------


# --- simulation (MuJoCo scene, tissue, rendering) --------------------------------------------


class SimError(RobotError):
    """Root of the errors of the MuJoCo simulation, its scenes and its renderer."""


class InvalidSimOption(SimError, ConfigError):
    """A scene, tissue, render or randomisation option is invalid (`option` is the field);
    `valid` says what is."""

    def __init__(self, option: str, value: object, valid: object) -> None:
        if isinstance(valid, (set, frozenset, list, tuple)):
            valid = sorted(valid)  # choices listed in order, as before
        ConfigError.__init__(self, option, value, valid)
        self.option = option


class SimulationDiverged(SimError):
    """The simulation produced NaN/inf or an exploding contact force at `time_s` [s]."""

    def __init__(self, cause: str, time_s: float, value: float | None = None) -> None:
        self.cause, self.time_s, self.value = cause, float(time_s), value
        extra = "" if value is None else f" (value {value:.6g})"
        super().__init__(f"simulation diverged at t={self.time_s:.4f} s: {cause}{extra}")


class ToolPunchedThrough(SimError):
    """A tool tip went through the tissue (`surface`: the shell or the rigid wall around it)."""

    def __init__(
        self,
        tool: str,
        time_s: float,
        below_m: float,
        limit_m: float,
        surface: str = "the deformed shell",
    ) -> None:
        self.tool, self.time_s, self.below_m, self.limit_m = tool, float(time_s), below_m, limit_m
        self.surface = surface
        super().__init__(
            f"tool {tool!r} punched through the tissue at t={self.time_s:.4f} s: "
            f"tip {below_m * 1e3:.2f} mm beyond {surface} "
            f"(limit {limit_m * 1e3:.2f} mm); ramp the tool, never step it"
        )


class MujocoWarning(SimError):
    """MuJoCo raised a warning (d.warning counter) during a run; `counts` names each."""

    def __init__(self, counts: dict[str, int], time_s: float) -> None:
        self.counts, self.time_s = dict(counts), float(time_s)
        shown = ", ".join(f"{k} x{v}" for k, v in sorted(self.counts.items()))
        super().__init__(f"MuJoCo warning at t={self.time_s:.4f} s: {shown}")


class RenderUnavailable(SimError):
    """No offscreen OpenGL context could be made (MUJOCO_GL backend `backend`)."""

    def __init__(self, backend: str, reason: str) -> None:
        self.backend, self.reason = backend, reason
        super().__init__(
            f"cannot render offscreen with MUJOCO_GL={backend!r}: {reason}; "
            f"valid backends: egl, osmesa, glfw (egl works headless here; "
            f"MUJOCO_GL is read when mujoco is first imported: import robot first)"
        )


# --- end of simulation errors ----------------------------------------------------------------
