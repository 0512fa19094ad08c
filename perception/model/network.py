"""EfficientNetV2-B0 force regressor in plain torch (the paper's network, section 2.2).

Backbone exactly as Keras `EfficientNetV2B0(include_top=False)`: stem conv3x3/2 (32) + BN + SiLU,
six stages of Fused-MBConv / MBConv(SE 0.25), head conv1x1 -> 1280 + BN + SiLU; residual adds
with stochastic depth (Keras `drop_connect_rate` 0.2 scaled by block index / 21). Then the
paper's regression head: GAP -> Dense(1024, ReLU) -> Dense(1, linear), with dropout before
each Dense (rate `head_dropout_p`) that MC-dropout samples at inference.

Parameter count: 7,171,473 trainable; 7,232,081 when the BatchNorm running mean/variance are
counted as Keras does (the paper prints 7,232,083). BN: eps 1e-3 and Keras momentum 0.9 (the
value `keras.applications.EfficientNetV2` uses) = torch momentum 0.1.

Input: float NCHW RGB in [0, 1] (what the paper feeds). Like Keras `include_preprocessing=True`
for the B variants, the model normalises with the ImageNet mean/std inside `embed()` (fixed
buffers, not parameters, not in the state dict), so a pretrained ImageNet backbone sees what it
was trained on and callers never normalise (`input_norm="per_crop"` normalises each crop by its
own statistics instead: INPUT_NORMS). Padding is symmetric (k // 2), not TF "same".

`flow_channel=True` builds the study's OF-2 comparator: a 4th input channel, the optical-flow
magnitude (perception.data.flow_channel), which the stem reads beside RGB and `embed()` passes
on unnormalised (it is already ~[0, 1]). `with_flow_channel` widens a 3-channel state dict
with zero weights for it, so a fine-tune from an RGB checkpoint starts as that checkpoint.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import NamedTuple

import torch
from torch import nn
from torch.nn import functional as F

from perception.errors import InvalidConfig, PretrainedWeightsMismatch

__all__ = [
    "ARCHITECTURE_ID",
    "EMBEDDING_DIM",
    "IMAGENET_MEAN",
    "IMAGENET_STD",
    "INPUT_NORMS",
    "STAGES",
    "ForceRegressor",
    "NetworkConfig",
    "ParameterCount",
    "StageSpec",
    "count_parameters",
    "load_pretrained_backbone",
    "with_flow_channel",
]

ARCHITECTURE_ID = "efficientnetv2-b0+gap+dense1024+dense1/v1"
EMBEDDING_DIM = 1280
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
INPUT_NORMS = ("imagenet", "per_crop")
"""How `embed()` normalises its input: the ImageNet mean/std (the paper's), or each crop by
its own per-channel mean and overall spread (a haze that blends the crop with a flat colour,
I' = (1 - a) I + a c, then changes nothing but the residual gradient of a across the crop)."""
_PER_CROP_EPS = 0.002  # [0, 1] units; robot-view crops spread 0.05-0.17, a flat cut-out ~0
_BN_EPS = 1e-3
_BN_MOMENTUM = 0.1  # torch convention; = Keras momentum 0.9 of EfficientNetV2


class StageSpec(NamedTuple):
    """One stage of the backbone, in Keras `DEFAULT_BLOCKS_ARGS` terms."""

    fused: bool
    expand_ratio: int
    kernel: int
    stride: int
    in_channels: int
    out_channels: int
    layers: int
    se_ratio: float


STAGES: tuple[StageSpec, ...] = (
    StageSpec(True, 1, 3, 1, 32, 16, 1, 0.0),
    StageSpec(True, 4, 3, 2, 16, 32, 2, 0.0),
    StageSpec(True, 4, 3, 2, 32, 48, 2, 0.0),
    StageSpec(False, 4, 3, 2, 48, 96, 3, 0.25),
    StageSpec(False, 6, 3, 1, 96, 112, 5, 0.25),
    StageSpec(False, 6, 3, 2, 112, 192, 8, 0.25),
)


@dataclass(frozen=True)
class NetworkConfig:
    """Network hyper-parameters; all but `flow_channel` (OF-2: +288 stem weights) keep the
    parameter count."""

    drop_connect_rate: float = 0.2
    head_dropout_p: float = 0.2
    input_norm: str = "imagenet"  # INPUT_NORMS
    flow_channel: bool = False  # OF-2: flow magnitude as a 4th input channel

    def __post_init__(self) -> None:
        for name in ("drop_connect_rate", "head_dropout_p"):
            value = getattr(self, name)
            if not 0.0 <= value < 1.0:
                raise InvalidConfig(name, value, "in [0, 1)")
        if self.input_norm not in INPUT_NORMS:
            raise InvalidConfig("input_norm", self.input_norm, f"one of {', '.join(INPUT_NORMS)}")


def _bn(channels: int) -> nn.BatchNorm2d:
    return nn.BatchNorm2d(channels, eps=_BN_EPS, momentum=_BN_MOMENTUM)


class ConvBnAct(nn.Sequential):
    """Conv (no bias) + BN (+ SiLU)."""

    def __init__(
        self, c_in: int, c_out: int, k: int, stride: int = 1, groups: int = 1, act: bool = True
    ) -> None:
        layers: list[nn.Module] = [
            nn.Conv2d(c_in, c_out, k, stride, k // 2, groups=groups, bias=False),
            _bn(c_out),
        ]
        if act:
            layers.append(nn.SiLU(inplace=True))
        super().__init__(*layers)


class SqueezeExcite(nn.Module):
    """Keras SE: GAP -> conv1x1 (bias) SiLU -> conv1x1 (bias) sigmoid -> scale."""

    def __init__(self, channels: int, se_channels: int) -> None:
        super().__init__()
        self.reduce = nn.Conv2d(channels, se_channels, 1, bias=True)
        self.expand = nn.Conv2d(se_channels, channels, 1, bias=True)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        s = x.mean((2, 3), keepdim=True)
        s = torch.sigmoid(self.expand(F.silu(self.reduce(s))))
        return x * s


class DropPath(nn.Module):
    """Stochastic depth on the residual branch, per sample (Keras Dropout noise (N,1,1,1))."""

    def __init__(self, p: float) -> None:
        super().__init__()
        self.p = p

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if not self.training or self.p == 0.0:
            return x
        keep = 1.0 - self.p
        mask = torch.empty((x.shape[0], 1, 1, 1), dtype=x.dtype, device=x.device).bernoulli_(keep)
        return x * mask / keep


class FusedMBConv(nn.Module):
    """Fused-MBConv: conv kxk (expand) [+ conv1x1 project]; residual when shapes allow."""

    def __init__(self, c_in: int, c_out: int, expand: int, k: int, stride: int, drop: float):
        super().__init__()
        if expand != 1:
            self.expand = ConvBnAct(c_in, c_in * expand, k, stride)
            self.project = ConvBnAct(c_in * expand, c_out, 1, act=False)
        else:
            self.expand = nn.Identity()
            self.project = ConvBnAct(c_in, c_out, k, stride, act=True)
        self.residual = stride == 1 and c_in == c_out
        self.drop = DropPath(drop) if self.residual else nn.Identity()

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.project(self.expand(x))
        return x + self.drop(y) if self.residual else y


class MBConv(nn.Module):
    """MBConv: conv1x1 expand, depthwise kxk, SE, conv1x1 project; residual when shapes allow."""

    def __init__(
        self, c_in: int, c_out: int, expand: int, k: int, stride: int, se: float, drop: float
    ):
        super().__init__()
        mid = c_in * expand
        self.expand = ConvBnAct(c_in, mid, 1) if expand != 1 else nn.Identity()
        self.depthwise = ConvBnAct(mid, mid, k, stride, groups=mid)
        self.se = SqueezeExcite(mid, max(1, int(c_in * se))) if se > 0 else nn.Identity()
        self.project = ConvBnAct(mid, c_out, 1, act=False)
        self.residual = stride == 1 and c_in == c_out
        self.drop = DropPath(drop) if self.residual else nn.Identity()

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.project(self.se(self.depthwise(self.expand(x))))
        return x + self.drop(y) if self.residual else y


class EfficientNetV2B0Backbone(nn.Module):
    """Stem, 21 blocks, head conv -> feature map (N, 1280, H/32, W/32)."""

    def __init__(self, drop_connect_rate: float = 0.2, in_channels: int = 3) -> None:
        super().__init__()
        self.stem = ConvBnAct(in_channels, 32, 3, 2)
        total = sum(s.layers for s in STAGES)
        blocks: list[nn.Module] = []
        b = 0
        for spec in STAGES:
            for j in range(spec.layers):
                c_in = spec.in_channels if j == 0 else spec.out_channels
                stride = spec.stride if j == 0 else 1
                drop = drop_connect_rate * b / total
                if spec.fused:
                    blk = FusedMBConv(
                        c_in, spec.out_channels, spec.expand_ratio, spec.kernel, stride, drop
                    )
                else:
                    blk = MBConv(
                        c_in,
                        spec.out_channels,
                        spec.expand_ratio,
                        spec.kernel,
                        stride,
                        spec.se_ratio,
                        drop,
                    )
                blocks.append(blk)
                b += 1
        self.blocks = nn.Sequential(*blocks)
        self.head = ConvBnAct(STAGES[-1].out_channels, EMBEDDING_DIM, 1)
        self._init_weights()

    def _init_weights(self) -> None:
        # Keras CONV_KERNEL_INITIALIZER: VarianceScaling(2.0, fan_out, truncated normal).
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")
                if m.bias is not None:
                    nn.init.zeros_(m.bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(self.blocks(self.stem(x)))


class RegressionHead(nn.Module):
    """Dropout -> Dense(1024, ReLU) -> Dropout -> Dense(1, linear)."""

    def __init__(self, p: float) -> None:
        super().__init__()
        self.p = p
        self.fc1 = nn.Linear(EMBEDDING_DIM, 1024)
        self.fc2 = nn.Linear(1024, 1)

    def forward(self, emb: torch.Tensor) -> torch.Tensor:
        # MC-dropout at inference is perception.runtime.uncertainty.mc_head (one implementation)
        h = F.relu(self.fc1(F.dropout(emb, self.p, self.training)))
        return self.fc2(F.dropout(h, self.p, self.training)).squeeze(-1)


class ForceRegressor(nn.Module):
    """EfficientNetV2-B0 + GAP + Dense(1024) + Dense(1): image [0, 1] -> force [N]."""

    def __init__(self, config: NetworkConfig | None = None) -> None:
        super().__init__()
        self.config = config or NetworkConfig()
        in_channels = 4 if self.config.flow_channel else 3
        self.backbone = EfficientNetV2B0Backbone(self.config.drop_connect_rate, in_channels)
        self.head = RegressionHead(self.config.head_dropout_p)
        mean = torch.tensor(IMAGENET_MEAN).view(1, 3, 1, 1)
        std = torch.tensor(IMAGENET_STD).view(1, 3, 1, 1)
        self.register_buffer("input_mean", mean, persistent=False)
        self.register_buffer("input_std", std, persistent=False)

    def embed(self, x: torch.Tensor) -> torch.Tensor:
        """Image batch (N, 3, H, W) in [0, 1] (N, 4, H, W with the flow channel last)
        -> GAP embedding (N, 1280)."""
        flow = x[:, 3:] if self.config.flow_channel else None
        x = x[:, :3] if self.config.flow_channel else x
        if self.config.input_norm == "per_crop":
            x = x - x.mean((2, 3), keepdim=True)
            x = x / (x.std((1, 2, 3), keepdim=True) + _PER_CROP_EPS)
        else:
            x = (x - self.input_mean) / self.input_std
        if flow is not None:
            x = torch.cat([x, flow], 1)
        return self.backbone(x).mean((2, 3))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Image batch (N, 3, H, W) in [0, 1] -> force (N,) [N]."""
        return self.head(self.embed(x))


_STEM_WEIGHT = "backbone.stem.0.weight"


def with_flow_channel(state: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """A 3-channel ForceRegressor state dict for the flow-channel network: the stem's weights
    for the 4th channel zero (the output is the RGB network's until training moves them)."""
    w = state[_STEM_WEIGHT]
    if w.shape[1] != 3:
        raise InvalidConfig("state dict", f"stem of {w.shape[1]} input channels", "3 (RGB)")
    return {**state, _STEM_WEIGHT: torch.cat([w, torch.zeros_like(w[:, :1])], 1)}


class ParameterCount(NamedTuple):
    """Parameter counts in Keras terms."""

    trainable: int
    bn_statistics: int  # BatchNorm running mean + variance (Keras non-trainable weights)

    @property
    def keras_total(self) -> int:
        return self.trainable + self.bn_statistics


def count_parameters(model: nn.Module) -> ParameterCount:
    """Trainable parameters and BN running statistics (not num_batches_tracked)."""
    trainable = sum(p.numel() for p in model.parameters() if p.requires_grad)
    stats = sum(
        m.running_mean.numel() + m.running_var.numel()
        for m in model.modules()
        if isinstance(m, nn.BatchNorm2d)
    )
    return ParameterCount(trainable, stats)


def load_pretrained_backbone(model: ForceRegressor, path: str | os.PathLike) -> None:
    """Load a local backbone state dict (keys of `model.backbone.state_dict()`), strictly.

    Accepts a plain state dict or one whose keys carry a `backbone.` prefix (a full
    ForceRegressor state dict: its head keys are ignored). Never downloads anything.
    Raises PretrainedWeightsMismatch on any missing/unexpected key or shape difference.
    """
    from perception.errors import CheckpointError

    path = os.fspath(path)
    if not os.path.isfile(path):
        raise CheckpointError(path, "pretrained backbone file does not exist")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # corrupt / not a torch file
        raise CheckpointError(path, f"cannot read as a torch state dict ({exc})") from exc
    if not isinstance(state, dict):
        raise CheckpointError(path, f"holds a {type(state).__name__}, expected a state dict")
    if any(k.startswith("backbone.") for k in state):
        state = {k[len("backbone.") :]: v for k, v in state.items() if k.startswith("backbone.")}
    own = model.backbone.state_dict()
    missing = sorted(set(own) - set(state))
    unexpected = sorted(set(state) - set(own))
    wrong = sorted(
        f"{k}: {_shape_of(state[k])} != {tuple(own[k].shape)}"
        for k in set(own) & set(state)
        if not isinstance(state[k], torch.Tensor) or state[k].shape != own[k].shape
    )
    if missing or unexpected or wrong:
        raise PretrainedWeightsMismatch(path, missing, unexpected, wrong)
    model.backbone.load_state_dict({k: v.to(own[k].dtype) for k, v in state.items()})


def _shape_of(value: object) -> str:
    """Shape of a tensor, or the type name of anything else (a file may hold lists)."""
    if isinstance(value, torch.Tensor):
        return str(tuple(value.shape))
    return type(value).__name__
