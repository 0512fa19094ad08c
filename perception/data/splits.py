"""Train/validation/test splits: by sequence (default, no leakage) or by random frame (paper)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from perception.data.dataset import FrameRecord
from perception.errors import SplitError

__all__ = [
    "SPLIT_KINDS",
    "Split",
    "make_split",
    "split_by_frame",
    "split_by_sequence",
    "validation_halves",
]

SPLIT_KINDS = ("sequence", "frame")


class Split(NamedTuple):
    """Frame indices of each part (sorted)."""

    train: tuple[int, ...]
    val: tuple[int, ...]
    test: tuple[int, ...]

    def part(self, name: str) -> tuple[int, ...]:
        if name not in self._fields:
            raise SplitError(f"no part {name!r}", self._fields)
        return getattr(self, name)


def _counts(n: int, fractions: Sequence[float]) -> tuple[int, int, int]:
    n_val = max(1, round(n * fractions[1]))
    n_test = max(1, round(n * fractions[2]))
    n_train = n - n_val - n_test
    if n_train < 1:
        raise SplitError(f"{n} units are too few for a train/val/test split (need >= 3)")
    return n_train, n_val, n_test


def _check(fractions: Sequence[float]) -> None:
    if len(fractions) != 3 or min(fractions) <= 0 or abs(sum(fractions) - 1.0) > 1e-9:
        raise SplitError(f"fractions {tuple(fractions)} must be 3 positive numbers summing to 1")


def split_by_sequence(
    records: Sequence[FrameRecord], seed: int = 0, fractions: Sequence[float] = (0.6, 0.2, 0.2)
) -> Split:
    """Whole sequences go to one part (60/20/20 of the sequences), seeded: no test frame trains."""
    _check(fractions)
    seqs = sorted({r.sequence_id for r in records})
    n_train, n_val, _ = _counts(len(seqs), fractions)
    order = np.random.default_rng(seed).permutation(len(seqs))
    part_of = {}
    for rank, k in enumerate(order):
        part_of[seqs[k]] = 0 if rank < n_train else (1 if rank < n_train + n_val else 2)
    parts: list[list[int]] = [[], [], []]
    for i, r in enumerate(records):
        parts[part_of[r.sequence_id]].append(i)
    return Split(*(tuple(p) for p in parts))


def split_by_frame(
    records: Sequence[FrameRecord], seed: int = 0, fractions: Sequence[float] = (0.6, 0.2, 0.2)
) -> Split:
    """The paper's split: frames shuffled at random (neighbouring frames leak across parts)."""
    _check(fractions)
    n_train, n_val, _ = _counts(len(records), fractions)
    order = np.random.default_rng(seed).permutation(len(records))
    return Split(
        tuple(sorted(order[:n_train].tolist())),
        tuple(sorted(order[n_train : n_train + n_val].tolist())),
        tuple(sorted(order[n_train + n_val :].tolist())),
    )


def make_split(records: Sequence[FrameRecord], kind: str = "sequence", seed: int = 0) -> Split:
    """Split by `kind` ('sequence' or 'frame')."""
    if kind == "sequence":
        return split_by_sequence(records, seed)
    if kind == "frame":
        return split_by_frame(records, seed)
    raise SplitError(f"unknown split kind {kind!r}", SPLIT_KINDS)


def validation_halves(
    records: Sequence[FrameRecord], val: Sequence[int], seed: int = 0
) -> tuple[list[int], list[int]]:
    """The validation part cut by sequence into (selection, calibration) halves, seeded.

    Training early-stops on the selection half only, so the calibration half stays unseen by
    model selection: conformal factors fitted there hold on the test part (fitted on a half
    that chose the model, they undercover: measured 0.62 instead of 0.90).
    """
    names = sorted({records[i].sequence_id for i in val})
    if len(names) < 2:
        raise SplitError(f"{len(names)} validation sequence(s): need >= 2 to halve")
    order = np.random.default_rng([seed, 11]).permutation(len(names))
    cal = {names[k] for k in order[: len(names) // 2]}
    return [i for i in val if records[i].sequence_id not in cal], [
        i for i in val if records[i].sequence_id in cal
    ]
