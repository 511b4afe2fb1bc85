"""ADMFusionLoss: zero for a perfect prediction, geodesic = true angle, F2G accumulation, weighting."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from admbench.geometry import se3, torch_se3
from admbench.models import ADMFusionLoss
from admbench.models.losses import balance_loss


def _outputs(translation, euler, s=3):
    b, t = translation.shape[:2]
    uniform = torch.full((b, t, s), 1.0 / s)
    return {"translation": translation, "euler": euler, "weights": {"translation": uniform, "rotation": uniform}}


def _random_motion(b=2, t=5, seed=0):
    g = torch.Generator().manual_seed(seed)
    return torch.randn(b, t, 3, generator=g), 0.3 * torch.randn(b, t, 3, generator=g)


def test_perfect_prediction_gives_zero_loss():
    trans, euler = _random_motion()
    target = torch_se3.translation_euler_to_pose(trans, euler).double()
    terms = ADMFusionLoss(lambda_bal=0.5)(_outputs(trans, euler), target)
    for key in ("total", "pose", "f2f_translation", "f2f_rotation", "f2g_translation", "f2g_rotation", "balance"):
        assert abs(terms[key].item()) < 1e-5, key


def test_geodesic_term_equals_true_rotation_angle():
    trans = torch.zeros(1, 1, 3)
    angle = 0.7
    axis = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    rot = np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k  # Rodrigues
    target = torch.from_numpy(se3.make_pose(rot, np.zeros(3)))[None, None]
    terms = ADMFusionLoss()(_outputs(trans, torch.zeros(1, 1, 3)), target)
    assert float(terms["f2f_rotation"]) == pytest.approx(angle, abs=1e-5)
    assert float(terms["f2g_rotation"]) == pytest.approx(angle, abs=1e-5)  # one step: global = relative


def test_f2g_uses_accumulated_poses_and_matches_numpy():
    trans, euler = _random_motion(b=1, t=6, seed=3)
    rel = torch_se3.translation_euler_to_pose(trans, euler).double()
    np.testing.assert_allclose(torch_se3.accumulate(rel)[0].numpy(), se3.accumulate(rel[0].numpy()), atol=1e-9)
    # a constant translation error of 0.1 m per step grows along the accumulated trajectory
    shifted = trans + torch.tensor([0.1, 0.0, 0.0])
    terms = ADMFusionLoss(huber_delta=10.0)(_outputs(shifted, euler), rel)
    g_pred = se3.accumulate(torch_se3.translation_euler_to_pose(shifted, euler)[0].double().numpy())[1:]
    g_true = se3.accumulate(rel[0].numpy())[1:]
    err = g_pred[:, :3, 3] - g_true[:, :3, 3]
    expected = float(np.mean(np.sum(0.5 * err**2, axis=-1)))  # Huber in its quadratic zone
    assert float(terms["f2g_translation"]) == pytest.approx(expected, rel=1e-4)
    assert float(terms["f2f_translation"]) == pytest.approx(0.5 * 0.01, rel=1e-4)


def test_homoscedastic_weighting_and_gradients():
    trans, euler = _random_motion()
    target = torch_se3.translation_euler_to_pose(trans + 0.2, euler + 0.05).double()
    loss_fn = ADMFusionLoss(lambda_bal=0.0, s_t_init=0.4, s_r_init=-0.3)
    pred_t = trans.clone().requires_grad_(True)
    terms = loss_fn(_outputs(pred_t, euler), target)
    lt = terms["f2f_translation"] + terms["f2g_translation"]
    lr = terms["f2f_rotation"] + terms["f2g_rotation"]
    expected = math.exp(-0.4) * lt + math.exp(0.3) * lr + 0.4 - 0.3
    assert terms["total"].item() == pytest.approx(float(expected.detach()), rel=1e-6)
    terms["total"].backward()
    assert pred_t.grad is not None and torch.any(pred_t.grad != 0)
    assert float(loss_fn.s_t.grad) == pytest.approx(1 - math.exp(-0.4) * lt.item(), rel=1e-5)


def test_balance_loss_formula_and_switch():
    w = torch.tensor([[[0.7, 0.2, 0.1]], [[0.5, 0.4, 0.1]]])  # f = (0.6, 0.3, 0.1)
    f = np.array([0.6, 0.3, 0.1])
    assert float(balance_loss(w)) == pytest.approx(np.mean((f - 1 / 3) ** 2), rel=1e-6)
    trans, euler = _random_motion(b=2, t=1)
    target = torch_se3.translation_euler_to_pose(trans, euler)
    out = {"translation": trans, "euler": euler, "weights": {"translation": w, "rotation": w}}
    assert ADMFusionLoss(lambda_bal=2.0)(out, target)["total"].item() == pytest.approx(
        2.0 * np.mean((f - 1 / 3) ** 2), abs=1e-5)
    assert abs(ADMFusionLoss(lambda_bal=2.0, balance=False)(out, target)["total"].item()) < 1e-5


def test_target_shape_mismatch_is_an_error():
    trans, euler = _random_motion(b=2, t=4)
    with pytest.raises(ValueError, match=r"\(B, T, 4, 4\)"):
        ADMFusionLoss()(_outputs(trans, euler), torch.eye(4).expand(2, 3, 4, 4))
