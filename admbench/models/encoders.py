"""Per-sensor encoders: each turns one step (a frame pair, or the IMU window) into a d-vector.

Every encoder splits into `frame` (work done once per frame, cacheable) and `pair` (work that needs
both frames of a step), so that streaming inference pays one encoder pass per new frame. All end in
global pooling, so any input resolution works.
"""

from __future__ import annotations

import torch
from torch import nn

from admbench.models.resnet import pair_resnet


def conv_bn_relu(cin: int, cout: int, stride: int = 1, kernel: int = 3) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, kernel, stride, kernel // 2, bias=False),
                         nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class IMUEncoder(nn.Module):
    """Two-layer GRU over the N IMU samples of a step, last hidden state, linear projection."""

    def __init__(self, d_model: int, hidden: int):
        super().__init__()
        self.gru = nn.GRU(6, hidden, num_layers=2, batch_first=True)
        self.proj = nn.Linear(hidden, d_model)

    def forward(self, imu: torch.Tensor) -> torch.Tensor:
        """(N, samples, 6) -> (N, d)."""
        out, _ = self.gru(imu)
        return self.proj(out[:, -1])


class PairEncoder(nn.Module):
    """Base for encoders of stacked frame pairs: the per-frame part is the raw frame itself."""

    def frame(self, x: torch.Tensor) -> torch.Tensor:
        return x

    def pair(self, prev: torch.Tensor, cur: torch.Tensor) -> torch.Tensor:
        return self.forward(torch.cat([prev, cur], dim=1))


class ImageEncoder(PairEncoder):
    """ResNet-18/34 on [I_{t-1}; I_t] (6 channels), global pool, linear projection."""

    def __init__(self, d_model: int, depth: int, weights: str | None, width: int = 64):
        super().__init__()
        self.backbone = pair_resnet(depth, weights, in_channels=6, width=width)
        self.proj = nn.Linear(self.backbone.out_features, d_model)

    def forward(self, pair: torch.Tensor) -> torch.Tensor:
        return self.proj(self.backbone(pair))


class ResidualBlock(nn.Module):
    """RAFT's residual unit: two 3x3 conv-norm-ReLU, 1x1 projection shortcut when shape changes."""

    def __init__(self, cin: int, cout: int, stride: int = 1):
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, stride, 1)
        self.conv2 = nn.Conv2d(cout, cout, 3, 1, 1)
        self.norm1, self.norm2 = nn.BatchNorm2d(cout), nn.BatchNorm2d(cout)
        self.relu = nn.ReLU(inplace=True)
        self.shortcut = (nn.Identity() if stride == 1 and cin == cout else
                         nn.Sequential(nn.Conv2d(cin, cout, 1, stride), nn.BatchNorm2d(cout)))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.relu(self.norm1(self.conv1(x)))
        y = self.relu(self.norm2(self.conv2(y)))
        return self.relu(self.shortcut(x) + y)


class RadarEncoder(PairEncoder):
    """RAFT-style encoder on the stacked BEV pair: 7x7 conv, three residual stages, pool, linear."""

    def __init__(self, d_model: int, channels: list[int], blocks: int, in_channels: int = 3):
        super().__init__()
        c1, c2, c3 = channels
        self.stem = nn.Sequential(nn.Conv2d(2 * in_channels, c1, 7, 2, 3), nn.BatchNorm2d(c1), nn.ReLU(inplace=True))
        stages, cin = [], c1
        for cout, stride in ((c1, 1), (c2, 2), (c3, 2)):
            stages.append(nn.Sequential(*[ResidualBlock(cin if i == 0 else cout, cout, stride if i == 0 else 1)
                                          for i in range(blocks)]))
            cin = cout
        self.stages = nn.Sequential(*stages)
        self.proj = nn.Linear(c3, d_model)

    def forward(self, pair: torch.Tensor) -> torch.Tensor:
        return self.proj(self.stages(self.stem(pair)).mean(dim=(2, 3)))


class LidarEncoder(nn.Module):
    """Normal and vertex CNN streams per frame, then a motion encoder on (f_{t-1}, f_t, f_t - f_{t-1}).

    The streams run once per frame (cacheable); only the motion encoder needs the pair.
    """

    def __init__(self, d_model: int, channels: list[int], motion_channels: list[int]):
        super().__init__()

        def stream() -> nn.Sequential:
            layers, cin = [], 3
            for cout in channels:
                layers.append(conv_bn_relu(cin, cout, stride=2))
                cin = cout
            return nn.Sequential(*layers)

        self.normal_stream, self.vertex_stream = stream(), stream()
        layers, cin = [], 3 * 2 * channels[-1]
        for cout in motion_channels:
            layers.append(conv_bn_relu(cin, cout, stride=2))
            cin = cout
        self.motion = nn.Sequential(*layers)
        self.mlp = nn.Sequential(nn.Linear(cin, d_model), nn.GELU(), nn.Linear(d_model, d_model))

    def frame(self, lidar: torch.Tensor) -> torch.Tensor:
        """(N, 6, H, W) [normals; vertices] -> per-frame feature map f."""
        return torch.cat([self.normal_stream(lidar[:, :3]), self.vertex_stream(lidar[:, 3:])], dim=1)

    def pair(self, prev: torch.Tensor, cur: torch.Tensor) -> torch.Tensor:
        m = self.motion(torch.cat([prev, cur, cur - prev], dim=1))
        return self.mlp(m.mean(dim=(2, 3)))
