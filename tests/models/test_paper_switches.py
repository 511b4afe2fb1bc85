"""The paper's equations one switch away: paper.yaml sets them, each computes what its equation says, and the
defaults keep admbench's own forms (the tiny model's parameters and outputs unchanged)."""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import pytest
import torch
from torch import nn

from admbench.config import load_config
from admbench.errors import ConfigError
from admbench.models import ADMFusion, ModelConfig, build_model, parameter_table
from admbench.models.config import PAPER_FORMS
from admbench.models.fusion import CrossTaskAttention, Head, TemporalSelfAttention
from admbench.models.routers import make_router, mlp

#: admbench's forms, the defaults (and tiny.yaml's values).
TODAY = {"router_residual": True, "temporal_block": "transformer", "cross_task_residual": True,
         "head_init_scale": 0.01}


def mha(attn: nn.MultiheadAttention, q: torch.Tensor, kv: torch.Tensor) -> torch.Tensor:
    """Standard multi-head attention (Vaswani et al.) written out on `attn`'s own weights: (N, L, d) queries."""
    d, h = attn.embed_dim, attn.num_heads
    wq, wk, wv = attn.in_proj_weight.chunk(3)
    bq, bk, bv = attn.in_proj_bias.chunk(3)

    def split(x: torch.Tensor) -> torch.Tensor:  # (N, L, d) -> (N, h, L, d/h)
        return x.reshape(*x.shape[:-1], h, d // h).transpose(-3, -2)

    queries, keys, values = split(q @ wq.T + bq), split(kv @ wk.T + bk), split(kv @ wv.T + bv)
    a = torch.softmax(queries @ keys.transpose(-1, -2) / math.sqrt(d // h), dim=-1)  # Eq. 2
    y = (a @ values).transpose(-3, -2).reshape(q.shape)                                # Eq. 3, per head
    return y @ attn.out_proj.weight.T + attn.out_proj.bias


def two_layer(seq: nn.Sequential, x: torch.Tensor) -> torch.Tensor:
    """Linear-GELU-Linear on `seq`'s weights."""
    first, last = seq[0], seq[2]
    hidden = torch.nn.functional.gelu(x @ first.weight.T + first.bias)
    return hidden @ last.weight.T + (0 if last.bias is None else last.bias)


def test_paper_config_sets_every_paper_form():
    model, _, cfg = build_model("paper")
    for key, value in PAPER_FORMS.items():
        assert getattr(cfg.model, key) == value and getattr(model.config, key) == value, key
    for branch in (model.branch_translation, model.branch_rotation):
        assert branch.asmoe.router.residual is False
        assert isinstance(branch.temporal_attn, TemporalSelfAttention)
    for cross in (model.cross_translation, model.cross_rotation):
        assert cross.residual is False and not hasattr(cross, "norm_q")
    assert model.head_translation.net[-1][-1].bias.abs().sum() > 0  # PyTorch's init, not zeroed
    assert parameter_table(model)[-1][1] == 33_721_254  # the paper's ~34 M (its equations, ResNet-34)


def test_tiny_config_keeps_admbench_forms_and_defaults_are_them():
    assert {k: load_config("tiny")["model"][k] for k in TODAY} == TODAY
    assert {k: getattr(ModelConfig(), k) for k in TODAY} == TODAY


def test_router_without_residual_is_mlp_of_mha(make_config):
    """Eq. 2-5: l_s = MLP_route(y_s), y = MHA(X), w = softmax over sensors; with the residual MLP(x + MHA(X))."""
    torch.manual_seed(0)
    n, s, d = 5, 3, 16
    x = torch.randn(n, s, d)
    valid = torch.ones(n, s, dtype=torch.bool)
    for residual in (False, True):
        router = make_router("attention", d, 2, 8, s, residual=residual)
        y = mha(router.attn.attn, x, x)
        logits = two_layer(router.route, x + y if residual else y)
        torch.testing.assert_close(router(x, valid), torch.softmax(logits, dim=1), rtol=1e-5, atol=1e-6)
    for kind in ("feature_attention", "nn_attention"):
        assert make_router(kind, d, 2, 8, s, residual=False).residual is False
    model = ADMFusion(make_config(router_residual=False))
    assert model.branch_rotation.asmoe.router.residual is False


def test_temporal_attention_block_is_mha_of_z():
    """Eq. 7: ẑ = MHA(z) over the T steps, nothing else (no residual, norm or feed-forward layer)."""
    torch.manual_seed(0)
    block = TemporalSelfAttention(16, 2, dropout=0.0)
    z = torch.randn(3, 7, 16)
    torch.testing.assert_close(block(z), mha(block.attn, z, z), rtol=1e-5, atol=1e-6)
    assert sum(p.numel() for p in block.parameters()) == 4 * 16 * 16 + 4 * 16


def test_cross_task_attention_without_residual_is_plain_cross_attention():
    """Eq. 8-9: h^t = CrossAttn(Q = ẑ^t, K = V = ẑ^r)."""
    torch.manual_seed(0)
    cross = CrossTaskAttention(16, 2, dropout=0.0, residual=False)
    q, kv = torch.randn(3, 7, 16), torch.randn(3, 7, 16)
    torch.testing.assert_close(cross(q, kv), mha(cross.attn, q, kv), rtol=1e-5, atol=1e-6)
    assert not any(isinstance(m, nn.LayerNorm) for m in cross.modules())


def test_head_init_scale_one_leaves_pytorchs_init():
    torch.manual_seed(0)
    paper = Head(16, 8, init_scale=1.0)
    torch.manual_seed(0)
    scaled = Head(16, 8)
    torch.manual_seed(0)
    plain = nn.Sequential(nn.LayerNorm(16), mlp(16, 8, 3))
    for (name, p), q in zip(paper.net.named_parameters(), plain.parameters()):
        assert torch.equal(p, q), name
    out_s, out_p = scaled.net[-1][-1], plain[-1][-1]
    assert torch.equal(out_s.weight, out_p.weight * Head.OUTPUT_INIT_SCALE) and not out_s.bias.any()


def test_paper_forms_model_composes_the_equations(make_config, make_batch):
    """The whole fusion stage with every paper form: ASMoE -> MHA(z) -> CrossAttn -> heads, written out."""
    torch.manual_seed(0)
    model = ADMFusion(make_config(sensors="LIO", **PAPER_FORMS)).eval()
    batch = make_batch(model.sensors)
    with torch.no_grad():
        feats, valid = model.encode_window(batch)
        out = model.forward_features(feats, valid)
        x = torch.stack([model.temporal[n](feats[:, :, i]) for i, n in enumerate(model.sensors)], dim=2)
        b, t, s, d = x.shape
        z = {}
        for task, branch in (("t", model.branch_translation), ("r", model.branch_rotation)):
            tokens = x.reshape(b * t, s, d)
            router = branch.asmoe.router
            w = torch.softmax(two_layer(router.route, mha(router.attn.attn, tokens, tokens)), dim=1)
            experts = torch.stack([e(tokens[:, i]) for i, e in enumerate(branch.asmoe.experts)], dim=1)
            fused = branch.asmoe.out((w * experts).sum(dim=1)).reshape(b, t, d)
            z[task] = mha(branch.temporal_attn.attn, fused, fused)
        h_t = mha(model.cross_translation.attn, z["t"], z["r"])
        h_r = mha(model.cross_rotation.attn, z["r"], z["t"])
    torch.testing.assert_close(out["translation"], model.head_translation(h_t), rtol=1e-4, atol=1e-6)
    torch.testing.assert_close(out["euler"], model.head_rotation(h_r) * model.config.rotation_unit,
                               rtol=1e-4, atol=1e-6)


# state_dict names and shapes of the tiny model per sensor set, and its parameter count, before the switches
TINY_LAYOUT = {"LO": (104_598, "339bf3b36af4e790"), "VO": (766_566, "99f64a038bfe4eeb"),
               "LIO": (132_854, "db49d187a012c728"), "VIO": (794_822, "e70525e3a4ba4f3b"),
               "LVIO": (858_454, "47739005eacac29f"), "RLVIO": (888_334, "9ca4b3a716670a10")}


@pytest.mark.parametrize("sensors", list(TINY_LAYOUT))
def test_tiny_defaults_equal_todays_forms_set_explicitly(sensors, make_batch):
    torch.manual_seed(0)
    default, _, _ = build_model("tiny", [f"model.sensors={sensors}"])
    torch.manual_seed(0)
    explicit, _, _ = build_model("tiny", [f"model.sensors={sensors}"] + [
        f"model.{k}={str(v).lower()}" for k, v in TODAY.items()])
    layout = ";".join(f"{k}:{tuple(v.shape)}" for k, v in default.state_dict().items())
    assert (parameter_table(default)[-1][1], hashlib.sha256(layout.encode()).hexdigest()[:16]) == TINY_LAYOUT[sensors]
    a, b = default.state_dict(), explicit.state_dict()
    assert list(a) == list(b) and all(torch.equal(a[k], b[k]) for k in a)
    batch = make_batch(default.sensors)
    with torch.no_grad():
        out_a, out_b = default.eval()(batch), explicit.eval()(batch)
    for key in ("translation", "euler"):
        assert torch.equal(out_a[key], out_b[key])


def test_paper_yaml_itself_sets_each_paper_form_and_tiny_keeps_the_defaults():
    """The bundled files hold overrides only: each paper-faithful switch differs from its default, so it is
    paper.yaml's own line that sets it; tiny.yaml sets none (it trains admbench's forms, the defaults)."""
    from importlib import resources

    from admbench.config.fields import default_of
    from admbench.yaml_io import load_yaml

    def bundled(name):
        return load_yaml((resources.files("admbench") / "configs" / f"{name}.yaml").read_text(), name)

    paper, tiny = bundled("paper"), bundled("tiny")
    for key, value in PAPER_FORMS.items():
        assert default_of(ModelConfig, key) == TODAY[key] != value, key
        assert paper["model"][key] == value, key
        assert key not in tiny["model"], key
    train = load_config("paper")["train"]   # the paper's training: AdamW, lr 1e-3, batch 4, T = 10, 50 epochs
    assert (train["optimizer"], train["lr"], train["batch_size"], train["window"], train["epochs"]) == \
        ("adamw", 1e-3, 4, 10, 50)


def test_paper_with_admbench_forms_has_the_former_paper_count():
    model, _, _ = build_model("paper", [f"model.{k}={str(v).lower()}" for k, v in TODAY.items()])
    assert parameter_table(model)[-1][1] == 34_776_486


@pytest.mark.parametrize("override, match", [
    ("model.temporal_block=ffn", "temporal_block"), ("model.router_residual=1", "router_residual"),
    ("model.cross_task_residual=yes_please", "cross_task_residual"), ("model.head_init_scale=0", "head_init_scale"),
    ("model.router_residul=false", "unknown key")])
def test_switch_values_are_checked(override, match):
    with pytest.raises(ConfigError, match=match):
        build_model("tiny", [override])


def test_docs_table_names_every_switch():
    doc = (Path(__file__).resolve().parents[2] / "docs" / "model.md").read_text()
    table = doc[doc.index("## The paper vs admbench"):]
    for key in PAPER_FORMS:
        assert f"`model.{key}" in table, key


def test_paper_forms_model_trains_every_parameter(make_config, make_batch):
    from tests.models.test_model import _grad_check

    torch.manual_seed(0)
    model = ADMFusion(make_config(**PAPER_FORMS))
    batch = make_batch(model.sensors)
    batch["valid"]["imu"][0, 0] = False  # an invalid step, so the learned missing token is used too
    _grad_check(model, batch)
