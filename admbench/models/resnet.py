"""ResNet-18/34 for the image encoder, torchvision when importable, else an identical plain-torch copy.

The plain copy uses torchvision's exact module and parameter names (`conv1`, `bn1`, `layer1.0.conv1`,
`layer2.0.downsample.0`, `fc`, ...) so an ImageNet `.pth` saved by torchvision loads with strict=True.
"""

from __future__ import annotations

import logging
from pathlib import Path

import torch
from torch import nn

from admbench.errors import InputError

log = logging.getLogger(__name__)

_LAYERS = {18: [2, 2, 2, 2], 34: [3, 4, 6, 3]}


class BasicBlock(nn.Module):
    """torchvision's BasicBlock (two 3x3 convolutions, identity or 1x1 downsample shortcut)."""

    expansion = 1

    def __init__(self, inplanes: int, planes: int, stride: int = 1, downsample: nn.Module | None = None):
        super().__init__()
        self.conv1 = nn.Conv2d(inplanes, planes, 3, stride, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(planes)
        self.relu = nn.ReLU(inplace=True)
        self.conv2 = nn.Conv2d(planes, planes, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(planes)
        self.downsample = downsample

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        identity = x if self.downsample is None else self.downsample(x)
        out = self.relu(self.bn1(self.conv1(x)))
        out = self.bn2(self.conv2(out))
        return self.relu(out + identity)


class ResNet(nn.Module):
    """torchvision.models.ResNet restricted to BasicBlock (depth 18 and 34), same names and init."""

    def __init__(self, layers: list[int], num_classes: int = 1000, width: int = 64):
        super().__init__()
        self.inplanes = width
        self.conv1 = nn.Conv2d(3, width, 7, 2, 3, bias=False)
        self.bn1 = nn.BatchNorm2d(width)
        self.relu = nn.ReLU(inplace=True)
        self.maxpool = nn.MaxPool2d(3, 2, 1)
        self.layer1 = self._make_layer(width, layers[0])
        self.layer2 = self._make_layer(2 * width, layers[1], stride=2)
        self.layer3 = self._make_layer(4 * width, layers[2], stride=2)
        self.layer4 = self._make_layer(8 * width, layers[3], stride=2)
        self.avgpool = nn.AdaptiveAvgPool2d((1, 1))
        self.fc = nn.Linear(8 * width, num_classes)
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")
            elif isinstance(m, nn.BatchNorm2d):
                nn.init.constant_(m.weight, 1)
                nn.init.constant_(m.bias, 0)

    def _make_layer(self, planes: int, blocks: int, stride: int = 1) -> nn.Sequential:
        downsample = None
        if stride != 1 or self.inplanes != planes:
            downsample = nn.Sequential(nn.Conv2d(self.inplanes, planes, 1, stride, bias=False), nn.BatchNorm2d(planes))
        layers = [BasicBlock(self.inplanes, planes, stride, downsample)]
        self.inplanes = planes
        layers += [BasicBlock(planes, planes) for _ in range(1, blocks)]
        return nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self.maxpool(self.relu(self.bn1(self.conv1(x))))
        x = self.layer4(self.layer3(self.layer2(self.layer1(x))))
        return self.fc(torch.flatten(self.avgpool(x), 1))


def plain_resnet(depth: int, width: int = 64) -> ResNet:
    """The plain-torch ResNet-18/34 (used when torchvision is not importable, and in tests).

    ``width`` < 64 narrows every stage (same names, smaller tensors) for CPU-sized configs; only
    width 64 is the network that torchvision weight files fit.
    """
    if depth not in _LAYERS:
        raise ValueError(f"ResNet depth must be one of {sorted(_LAYERS)}, got {depth}")
    return ResNet(_LAYERS[depth], width=width)


def make_resnet(depth: int, width: int = 64) -> nn.Module:
    """torchvision's resnet18/34 (random init) when importable, else `plain_resnet`; same state-dict keys."""
    if width != 64:
        return plain_resnet(depth, width)
    try:
        from torchvision import models as tv_models  # noqa: PLC0415
    except ImportError:
        return plain_resnet(depth)
    return getattr(tv_models, f"resnet{depth}")(weights=None)


def load_weight_file(net: nn.Module, path: str | Path) -> None:
    """Load a torchvision-format state dict (strict): a wrong file is an error, not a half-loaded net."""
    path = Path(path)
    if not path.is_file():
        raise InputError("ResNet weight file not found", path=path)
    state = torch.load(path, map_location="cpu", weights_only=True)
    if isinstance(state, dict) and "state_dict" in state and isinstance(state["state_dict"], dict):
        state = state["state_dict"]
    try:
        net.load_state_dict(state, strict=True)
    except RuntimeError as exc:
        raise InputError(f"not a torchvision ResNet state dict of this depth: {str(exc).splitlines()[0]}",
                         path=path) from exc


def widen_first_conv(net: nn.Module, in_channels: int) -> None:
    """Replace `conv1` by an `in_channels` conv initialised from the 3-channel weights.

    Convention (timm's ``adapt_input_conv``): the RGB kernel is tiled over the new channels and
    scaled by 3 / in_channels (here 1/2 for a stacked pair), so a pair of identical frames gives the
    same first-layer activations as the pretrained network on one frame.
    """
    old = net.conv1
    repeats = -(-in_channels // old.in_channels)
    weight = old.weight.detach().repeat(1, repeats, 1, 1)[:, :in_channels] * (old.in_channels / in_channels)
    new = nn.Conv2d(in_channels, old.out_channels, old.kernel_size, old.stride, old.padding, bias=False)
    with torch.no_grad():
        new.weight.copy_(weight)
    net.conv1 = new


def pair_resnet(depth: int, weights: str | Path | None, in_channels: int = 6, width: int = 64) -> nn.Module:
    """ResNet trunk for stacked frame pairs: weights from a file (or random init, logged), wide conv1, no fc."""
    if weights and width != 64:
        raise InputError(f"a torchvision weight file fits only resnet_width 64, not {width}", path=weights)
    net = make_resnet(depth, width)
    if weights:
        load_weight_file(net, weights)
        log.info("image encoder: ResNet-%d weights loaded from %s", depth, weights)
    else:
        # Said once by training from scratch (`admbench.train.run`), not here: predict, resume and
        # --init-from build the same trunk and then load its weights from a checkpoint.
        log.debug("image encoder: ResNet-%d built with random weights", depth)
    widen_first_conv(net, in_channels)
    net.out_features = net.fc.in_features
    net.fc = nn.Identity()
    return net
