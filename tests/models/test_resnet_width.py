"""Narrow ResNets for CPU configs keep torchvision's names; weight files need the full width."""

import pytest
import torch

from admbench.errors import InputError
from admbench.models.resnet import pair_resnet, plain_resnet


def test_narrow_resnet_keeps_names_and_encodes_pairs():
    full, narrow = plain_resnet(18), plain_resnet(18, width=16)
    assert list(full.state_dict()) == list(narrow.state_dict())
    assert narrow.layer4[0].conv1.out_channels == 128
    net = pair_resnet(18, None, in_channels=6, width=16)
    assert net(torch.zeros(2, 6, 48, 160)).shape == (2, net.out_features) and net.out_features == 128


def test_weight_file_with_narrow_width_is_refused(tmp_path):
    path = tmp_path / "r18.pth"
    torch.save(plain_resnet(18).state_dict(), path)
    with pytest.raises(InputError, match="resnet_width 64"):
        pair_resnet(18, path, width=16)
    assert pair_resnet(18, path, width=64).out_features == 512
