"""torch Dataset over a ForceDataset subset: resize, optional augmentation, [0, 1] CHW float."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from torch.utils.data import Dataset

from perception.data.augment import AugmentConfig, augment
from perception.data.dataset import ForceDataset
from perception.runtime.preprocess import resize_rgb

__all__ = ["FrameTensorDataset"]


class FrameTensorDataset(Dataset):
    """Frames `indices` of `dataset` as (image (3, S, S) float32 in [0, 1], force [N] float32).

    Resized uint8 frames are cached in memory (S*S*3 bytes each) on first use, so epochs after
    the first read no PNG. Augmentation (training only) draws from a generator seeded with
    `seed`, advanced per sample, so an epoch sequence is reproducible.
    """

    def __init__(
        self,
        dataset: ForceDataset,
        indices: Sequence[int],
        size_px: int,
        augment_config: AugmentConfig | None = None,
        seed: int = 0,
        cache: bool = True,
    ) -> None:
        self.dataset = dataset
        self.indices = list(indices)
        self.size_px = size_px
        self.augment_config = augment_config
        self.rng = np.random.default_rng(seed)
        self._cache: dict[int, np.ndarray] | None = {} if cache else None

    def __len__(self) -> int:
        return len(self.indices)

    def image_uint8(self, k: int) -> np.ndarray:
        """Frame k of this subset, resized, RGB uint8 (S, S, 3), not augmented."""
        i = self.indices[k]
        if self._cache is not None and i in self._cache:
            return self._cache[i]
        img = resize_rgb(self.dataset.image(i), self.size_px)
        if self._cache is not None:
            self._cache[i] = img
        return img

    def forces_n(self) -> np.ndarray:
        return np.array([self.dataset.records[i].force_n for i in self.indices], np.float32)

    def __getitem__(self, k: int) -> tuple[torch.Tensor, torch.Tensor]:
        img = self.image_uint8(k)
        if self.augment_config is not None:
            img = augment(img, self.rng, self.augment_config)
        x = torch.from_numpy(np.ascontiguousarray(img.transpose(2, 0, 1))).float().div_(255.0)
        y = torch.tensor(self.dataset.records[self.indices[k]].force_n, dtype=torch.float32)
        return x, y
