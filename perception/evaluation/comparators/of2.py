"""OF-2: the CNN with the optical-flow magnitude as a 4th input channel (the study's
section 3.2), trained by `silsim train --flow-channel` (perception.data.flow_channel).

It is a second network, so it comes as a checkpoint, read here as it was trained: its own
input size and ROI, the flow from each frame's predecessor on its track, fp32 torch, one
pass, no mirror. Its control (`of2_control`) is read the same way: the same fine-tune without
the flow channel, so a difference between the two is the flow's, not the extra training's.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from haptics.bands import FORCE_RANGE_MAX_N
from perception.data.dataset import ForceDataset
from perception.data.torch_data import FrameTensorDataset

__all__ = ["predict_checkpoint_n"]


def predict_checkpoint_n(path: str, dataset: ForceDataset, indices: Sequence[int]) -> np.ndarray:
    """Point estimates [N] (clipped to the force range) of checkpoint `path` on `indices`."""
    from perception.model.checkpoint import load_checkpoint
    from perception.training.train import predict_embeddings

    ck = load_checkpoint(path)
    crops = FrameTensorDataset(
        dataset, indices, ck.input_size_px, cache=False, roi_half_width_m=ck.roi_half_width_m,
        flow_channel=ck.model.config.flow_channel,
    )  # fmt: skip
    _, force_n = predict_embeddings(ck.model.float(), crops)  # eval mode, dropout off
    return np.clip(force_n, 0.0, FORCE_RANGE_MAX_N)
