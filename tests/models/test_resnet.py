"""The plain-torch ResNet matches torchvision's names, shapes and sizes; first-conv widening."""

from __future__ import annotations

import logging

import pytest
import torch

from admbench.errors import InputError
from admbench.models.resnet import pair_resnet, plain_resnet, widen_first_conv

# torchvision's published parameter counts (torchvision.models docs: resnet18 / resnet34 weights tables)
TORCHVISION_PARAMS = {18: 11_689_512, 34: 21_797_672}


@pytest.mark.parametrize("depth", [18, 34])
def test_parameter_count_matches_torchvision(depth):
    net = plain_resnet(depth)
    assert sum(p.numel() for p in net.parameters()) == TORCHVISION_PARAMS[depth]


def test_torchvision_names_and_shapes():
    sd = plain_resnet(18).state_dict()
    expected = {
        "conv1.weight": (64, 3, 7, 7), "bn1.weight": (64,), "bn1.running_mean": (64,), "bn1.num_batches_tracked": (),
        "layer1.0.conv1.weight": (64, 64, 3, 3), "layer1.1.bn2.running_var": (64,),
        "layer2.0.downsample.0.weight": (128, 64, 1, 1), "layer2.0.downsample.1.running_mean": (128,),
        "layer4.1.conv2.weight": (512, 512, 3, 3), "fc.weight": (1000, 512), "fc.bias": (1000,),
    }
    for key, shape in expected.items():
        assert tuple(sd[key].shape) == shape, key
    assert "layer1.0.downsample.0.weight" not in sd  # torchvision has no shortcut conv in layer1
    assert len(sd) == 122  # torchvision resnet18: 62 parameters + 60 BN buffers
    assert len(plain_resnet(34).state_dict()) == 218


def test_state_dict_file_loads_strict_and_widens(tmp_path):
    source = plain_resnet(18)
    torch.manual_seed(1)
    state = {k: torch.randn_like(v.float()).to(v.dtype) if v.dtype.is_floating_point else v
             for k, v in source.state_dict().items()}
    path = tmp_path / "resnet18.pth"
    torch.save(state, path)
    net = pair_resnet(18, path)
    w3 = state["conv1.weight"]
    assert net.conv1.weight.shape == (64, 6, 7, 7)
    torch.testing.assert_close(net.conv1.weight[:, :3], w3 / 2)
    torch.testing.assert_close(net.conv1.weight[:, 3:], w3 / 2)
    torch.testing.assert_close(net.layer3[1].conv2.weight,
                               state["layer3.1.conv2.weight"])
    assert isinstance(net.fc, torch.nn.Identity)


def test_widened_conv_keeps_activation_scale_for_identical_pair():
    net = plain_resnet(18)
    conv3 = torch.nn.Conv2d(3, 64, 7, 2, 3, bias=False)
    conv3.load_state_dict(net.conv1.state_dict())
    widen_first_conv(net, 6)
    x = torch.randn(2, 3, 32, 32)
    torch.testing.assert_close(net.conv1(torch.cat([x, x], 1)), conv3(x), atol=1e-5, rtol=1e-5)


def test_bad_weight_files_are_clear_errors(tmp_path):
    with pytest.raises(InputError, match="not found"):
        pair_resnet(18, tmp_path / "missing.pth")
    path = tmp_path / "r34.pth"
    torch.save(plain_resnet(34).state_dict(), path)
    with pytest.raises(InputError, match="r34.pth.*not a torchvision ResNet state dict"):
        pair_resnet(18, path)


def test_random_init_is_said_by_training_from_scratch_only(caplog):
    from admbench.config import load_sections
    from admbench.models.build import model_from_config
    from admbench.train.run import say_image_init

    with caplog.at_level(logging.INFO, logger="admbench"):
        pair_resnet(18, None)             # predict, resume and --init-from build the trunk, then load weights
    assert "randomly initialised" not in caplog.text
    cfg = load_sections("tiny", ["model.sensors=VIO"])
    model, _ = model_from_config(cfg)
    with caplog.at_level(logging.INFO, logger="admbench"):
        say_image_init(cfg, model)
        say_image_init(load_sections("tiny"), model_from_config(load_sections("tiny"))[0])   # LIO: no camera
    assert caplog.text.count("ResNet-18 randomly initialised") == 1
