"""torch Dataset over a ForceDataset subset: resize (or a tip-centred ROI crop), optional
augmentation and appearance randomisation, [0, 1] CHW float; optionally OF-2's flow channel."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from torch.utils.data import Dataset

from perception.data.appearance import AppearanceConfig, randomize_appearance
from perception.data.augment import AugmentConfig, augment
from perception.data.dataset import ForceDataset
from perception.data.flow_channel import flow_uint8, previous_in_track
from perception.errors import InvalidConfig
from perception.runtime.preprocess import resize_rgb
from perception.runtime.roi import RoiConfig, TipView, crop_roi, roi_side_px

__all__ = ["FrameTensorDataset", "select_estimable"]


def select_estimable(dataset: ForceDataset, indices: Sequence[int]) -> list[int]:
    """The indices whose tip position is recorded and visible (what a ROI model can see)."""
    return [i for i in indices if dataset.records[i].has_tip and dataset.records[i].tip_visible]


class FrameTensorDataset(Dataset):
    """Frames `indices` of `dataset` as (image (3, S, S) float32 in [0, 1], force [N] float32).

    Resized uint8 frames are cached in memory (S*S*3 bytes each) on first use, so epochs after
    the first read no PNG. Augmentation and appearance randomisation (training only) draw
    from a generator seeded with `seed`, advanced per sample, so an epoch sequence is
    reproducible. With `roi_half_width_m` > 0 each item is the runtime's ROI crop
    (perception.runtime.roi) around the record's tip pixel instead of the whole frame; every
    record must then have a tip position and scale (`select_estimable` keeps those that do
    and are visible). With `flow_channel` each item has a 4th channel, the flow magnitude from
    the previous frame of its track (perception.data.flow_channel), cut at the same place; the
    appearance nuisances touch RGB only.
    """

    def __init__(
        self,
        dataset: ForceDataset,
        indices: Sequence[int],
        size_px: int,
        augment_config: AugmentConfig | None = None,
        seed: int = 0,
        cache: bool = True,
        roi_half_width_m: float = 0.0,
        appearance_config: AppearanceConfig | None = None,
        flow_channel: bool = False,
    ) -> None:
        self.dataset = dataset
        self.indices = list(indices)
        self.size_px = size_px
        self.roi = RoiConfig(roi_half_width_m) if roi_half_width_m > 0 else None
        if self.roi is not None:
            bad = [i for i in self.indices if not dataset.records[i].has_tip]
            if bad:
                raise InvalidConfig(
                    "roi_half_width_m",
                    roi_half_width_m,
                    f"0 for this dataset: {len(bad)} frame(s) have no tip_u_px/tip_v_px/"
                    f"tip_px_per_m (first: {dataset.records[bad[0]].filename!r})",
                )
        self.augment_config = augment_config
        self.appearance_config = appearance_config
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self._cache: dict[int, np.ndarray] | None = {} if cache else None
        self._previous = previous_in_track(dataset.records) if flow_channel else None

    def __len__(self) -> int:
        return len(self.indices)

    def image_uint8(self, k: int) -> np.ndarray:
        """Frame k of this subset, resized, RGB uint8 (S, S, 3) (+ the flow channel: 4), not
        augmented."""
        i = self.indices[k]
        if self._cache is not None and i in self._cache:
            return self._cache[i]
        img = self._cut(i, i)
        if self._previous is not None:
            prev = self._previous[i]
            img = np.dstack([img, flow_uint8(None if prev is None else self._cut(prev, i), img)])
        if self._cache is not None:
            self._cache[i] = img
        return img

    def _cut(self, frame: int, at: int) -> np.ndarray:
        """Frame `frame` resized, or cut at record `at`'s ROI (RGB uint8 (S, S, 3))."""
        full = self.dataset.image(frame)
        if self.roi is None:
            return resize_rgb(full, self.size_px)
        r = self.dataset.records[at]
        tip = TipView(r.tip_u_px, r.tip_v_px, r.tip_visible, r.tip_px_per_m)
        return crop_roi(full, r.tip_u_px, r.tip_v_px, roi_side_px(tip, self.roi), self.size_px)

    def forces_n(self) -> np.ndarray:
        return np.array([self.dataset.records[i].force_n for i in self.indices], np.float32)

    def __getitem__(self, k: int) -> tuple[torch.Tensor, torch.Tensor]:
        img = self.image_uint8(k)
        if self.augment_config is not None:
            img = augment(img, self.rng, self.augment_config)
        if self.appearance_config is not None:
            rgb = img if img.shape[2] == 3 else np.ascontiguousarray(img[..., :3])
            rgb = randomize_appearance(rgb, self.rng, self.appearance_config)
            img = rgb if img.shape[2] == 3 else np.dstack([rgb, img[..., 3]])
        x = torch.from_numpy(np.ascontiguousarray(img.transpose(2, 0, 1))).float().div_(255.0)
        y = torch.tensor(self.dataset.records[self.indices[k]].force_n, dtype=torch.float32)
        return x, y
