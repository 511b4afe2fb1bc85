"""Per-sensor routers must single out the sensor whose token changed (a degraded one), from init on.

The routers that score each sensor from its own token (per-sensor attention and its feature variant,
uncertainty) must move that sensor's weight most; the gating networks (nn, nn_attention) and GAT score
from a mix of all tokens by design and learn any dependence."""

import pytest
import torch

from admbench.models.routers import make_router


@pytest.mark.parametrize("kind", ["attention", "feature_attention", "uncertainty"])
def test_changing_one_sensor_token_moves_its_own_weight_most(kind):
    torch.manual_seed(1)
    d, s, n = 32, 3, 512
    router = make_router(kind, d, 2, 32, s)
    x = torch.nn.functional.layer_norm(torch.randn(n, s, d), (d,))
    changed = x.clone()
    changed[:, 2] = torch.nn.functional.layer_norm(x[:, 2] + torch.randn(n, d), (d,))
    valid = torch.ones(n, s, dtype=torch.bool)
    with torch.no_grad():
        dw = (router(changed, valid).mean(-1) - router(x, valid).mean(-1)).abs().mean(0)
    # the changed sensor's weight moves most; before the attention router's residual, all three moved alike
    assert dw[2] > 1.5 * dw[:2].max(), (kind, dw)
