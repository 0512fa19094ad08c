"""Errors of the perception package: one root, specific subclasses that keep the offending data."""

from __future__ import annotations

from collections.abc import Sequence


class PerceptionError(Exception):
    """Root of every error the perception package raises for bad input, data or checkpoints."""

    def __reduce__(self):
        # rebuilt as it is, not by calling __init__ with the message: a process pool's worker
        # (silsim sweep) pickles its error back to the parent, and the subclasses' __init__
        # take the offending data, not the message
        return (type(self).__new__, (type(self),), {**self.__dict__, "args": self.args})


def _first(items: Sequence[object], n: int = 6) -> str:
    shown = ", ".join(repr(i) for i in list(items)[:n])
    more = len(items) - n
    return shown + (f", ... (+{more} more)" if more > 0 else "")


class ConfigError(PerceptionError):
    """A configuration field or argument holds an invalid value: `field`, `value`, and `valid`
    (the valid range as text, or the list of valid choices), as in every silsim package."""

    def __init__(self, field: str, value: object, valid: object) -> None:
        if isinstance(valid, (set, frozenset, list, tuple)):
            valid = list(valid)
        self.field, self.value, self.valid = field, value, valid
        shown = ", ".join(map(str, valid)) if isinstance(valid, list) else valid
        super().__init__(f"{field}={value!r} is invalid; valid: {shown}")


InvalidConfig = ConfigError
"""The earlier name of ConfigError (the same class)."""


def check_seed(seed: object) -> None:
    """ConfigError unless `seed` is an int numpy's generators take (in [0, 2**32))."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**32:
        raise ConfigError("seed", seed, "an int in [0, 2**32)")


class DatasetNotFound(PerceptionError):
    """The dataset root or its labels.csv does not exist."""

    def __init__(self, path: str) -> None:
        self.path = path
        super().__init__(f"dataset not found: {path} (expected a folder holding labels.csv)")


class LabelsColumnMissing(PerceptionError):
    """labels.csv lacks one or more required columns."""

    def __init__(self, path: str, missing: Sequence[str], required: Sequence[str]) -> None:
        self.path, self.missing, self.required = path, list(missing), list(required)
        super().__init__(
            f"{path}: missing column(s) {', '.join(self.missing)}; "
            f"required columns: {', '.join(self.required)}"
        )


class InvalidForceLabel(PerceptionError):
    """A force_n entry is not a finite, non-negative number."""

    def __init__(self, path: str, row: int, filename: str, value: str) -> None:
        self.path, self.row, self.filename, self.value = path, row, filename, value
        super().__init__(
            f"{path} row {row} ({filename!r}): force_n={value!r} is not a finite number >= 0 "
            "(valid: a decimal number of newtons, e.g. 2.35)"
        )


class InvalidLabelField(PerceptionError):
    """Another labels.csv entry (t_s, sequence_id, view, path) is malformed."""

    def __init__(self, path: str, row: int, column: str, value: str, valid: str) -> None:
        self.path, self.row, self.column, self.value = path, row, column, value
        super().__init__(f"{path} row {row}: {column}={value!r} is invalid; valid: {valid}")


class ImageFileMissing(PerceptionError):
    """A labels.csv row points to an image file that does not exist."""

    def __init__(self, path: str, row: int, image_path: str) -> None:
        self.path, self.row, self.image_path = path, row, image_path
        super().__init__(
            f"{path} row {row}: image file {image_path!r} does not exist "
            "(paths are relative to the dataset root)"
        )


class ImageFormatError(PerceptionError):
    """An image (file or frame) has the wrong shape or dtype."""

    def __init__(self, source: str, shape: tuple, dtype: str, expected: str) -> None:
        self.source, self.shape, self.dtype, self.expected = source, tuple(shape), dtype, expected
        super().__init__(
            f"{source}: image of shape {self.shape} and dtype {dtype} is not valid; "
            f"expected {expected}"
        )


class NonFiniteFrame(PerceptionError):
    """A frame holds NaN or infinite values; no estimate is made from it."""

    def __init__(self, source: str, n_bad: int) -> None:
        self.source, self.n_bad = source, n_bad
        super().__init__(f"{source}: frame holds {n_bad} NaN/inf value(s); refusing to estimate")


class InvalidTimestamp(PerceptionError):
    """A frame's exposure time stamp is not a finite number of seconds."""

    def __init__(self, source: str, value: object) -> None:
        self.source, self.value = source, value
        super().__init__(
            f"{source}: t_exposure_s={value!r} is not a finite time; valid: the frame's "
            "mid-exposure time [s] (simulated or wall clock), e.g. Frame.t_exposure_s"
        )


class SplitError(PerceptionError):
    """A split cannot be made (too few sequences/frames, unknown split kind)."""

    def __init__(self, reason: str, choices: Sequence[str] = ()) -> None:
        self.reason, self.choices = reason, list(choices)
        extra = f"; valid choices: {', '.join(self.choices)}" if self.choices else ""
        super().__init__(f"cannot split dataset: {reason}{extra}")


class DatasetWriteError(PerceptionError):
    """The dataset writer was given data it cannot store consistently."""

    def __init__(self, root: str, reason: str) -> None:
        self.root, self.reason = root, reason
        super().__init__(f"dataset {root}: {reason}")


class TrainingDiverged(PerceptionError):
    """Training produced no finite validation loss: there are no best weights to keep."""

    def __init__(self, val_losses: Sequence[float]) -> None:
        self.val_losses = list(val_losses)
        super().__init__(
            f"validation loss was never finite ({len(self.val_losses)} epoch(s): "
            f"{_first(self.val_losses)}); no checkpoint written (lower --lr or check the labels)"
        )


class CheckpointError(PerceptionError):
    """A checkpoint file is missing, unreadable or not a silsim force checkpoint."""

    def __init__(self, path: str, reason: str) -> None:
        self.path, self.reason = path, reason
        super().__init__(f"checkpoint {path}: {reason}")


class CheckpointMismatch(CheckpointError):
    """A checkpoint of another architecture, input size or format than the one asked for."""

    def __init__(self, path: str, field: str, found: object, expected: object) -> None:
        self.field, self.found, self.expected = field, found, expected
        super().__init__(path, f"{field} is {found!r}, expected {expected!r}")


class PretrainedWeightsMismatch(PerceptionError):
    """A pretrained backbone state dict does not match the backbone's keys/shapes."""

    def __init__(
        self,
        path: str,
        missing: Sequence[str],
        unexpected: Sequence[str],
        wrong_shape: Sequence[str],
    ) -> None:
        self.path = path
        self.missing, self.unexpected, self.wrong_shape = (
            list(missing),
            list(unexpected),
            list(wrong_shape),
        )
        parts = []
        if self.missing:
            parts.append(f"{len(self.missing)} missing key(s): {_first(self.missing)}")
        if self.unexpected:
            parts.append(f"{len(self.unexpected)} unexpected key(s): {_first(self.unexpected)}")
        if self.wrong_shape:
            parts.append(f"{len(self.wrong_shape)} wrong shape(s): {_first(self.wrong_shape)}")
        super().__init__(
            f"pretrained backbone {path} does not fit EfficientNetV2-B0 "
            f"(keys as in ForceRegressor.backbone.state_dict()): {'; '.join(parts)}"
        )


class UnknownChoice(ConfigError):
    """A named option (perturbation kind, backend, split) is not one of the valid ones; a
    ConfigError whose field is `what` and whose valid choices are `choices`."""

    def __init__(self, what: str, value: object, choices: Sequence[str]) -> None:
        super().__init__(what, value, list(choices))
        self.what, self.choices = what, list(choices)


class ResumeMismatch(PerceptionError):
    """`--resume` with options that differ from the run being continued."""

    def __init__(self, path: str, differences: dict[str, tuple[object, object]]) -> None:
        self.path, self.differences = path, dict(differences)
        shown = "; ".join(f"{k}: saved {a!r}, now {b!r}" for k, (a, b) in self.differences.items())
        super().__init__(
            f"cannot resume {path}: {shown} (only epochs, max_train_s and threads may change; "
            "use the first run's options or train without --resume)"
        )
