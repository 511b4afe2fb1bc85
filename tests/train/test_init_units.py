"""--init-from keeps a fine-tuning in its units: heads converted to the new model's units, another motion frame
refused."""

import json

import pytest
import torch

from admbench.checkpoints.files import save_checkpoint
from admbench.cli.main import main
from admbench.config import load_sections
from admbench.errors import ConfigError
from admbench.models.build import model_from_config
from admbench.train.request import TrainingRequest
from admbench.train.run import run_training
from admbench.train.trainer import init_from_checkpoint
from admbench.windows.from_config import make_dataset
from tests.train.fake_store import make_fake_store
from tests.train.test_run_folders import FAST, one_line


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return make_fake_store(tmp_path_factory.mktemp("s") / "fake.zarr", frames=24)


def _model(*overrides):
    cfg = load_sections("tiny", FAST + list(overrides))
    torch.manual_seed(0)
    model, _ = model_from_config(cfg)
    return cfg, model.eval()


def _checkpoint(tmp_path, *overrides):
    """A checkpoint of a model whose heads were 'trained' (perturbed) in the given units."""
    cfg, model = _model(*overrides)
    with torch.no_grad():
        for head in (model.head_translation, model.head_rotation):
            out = head.net[-1][-1]
            out.weight.add_(torch.randn_like(out.weight) * 0.3)
            out.bias.add_(torch.randn_like(out.bias) * 0.3)
    path = save_checkpoint(tmp_path / "src" / "checkpoints" / "epoch_0001.pt", model=model, optimizer=None, epoch=1,
                           step=1, config=cfg.to_dict())
    return cfg, model, path


def _batch(store, cfg):
    data = make_dataset(cfg, [store], None, augment=False)
    items = [data[i] for i in range(2)]
    return {k: torch.stack([it["inputs"][k] for it in items]) for k in items[0]["inputs"]}


def test_heads_trained_in_other_units_give_the_same_motion_after_init(store, tmp_path):
    src_cfg, src, path = _checkpoint(tmp_path, "model.rotation_unit=0.01", "model.translation_unit=1.0")
    dst_cfg, dst = _model("model.rotation_unit=1.0", "model.translation_unit=0.5")
    report = init_from_checkpoint(dst, path, sections=dst_cfg)
    assert report["units_converted"] == {"translation": {"from": 1.0, "to": 0.5, "scale": 2.0},
                                         "rotation": {"from": 0.01, "to": 1.0, "scale": 0.01}}
    batch = _batch(store, src_cfg)
    with torch.no_grad():
        a, b = src(batch), dst(batch)
    assert a["euler"].abs().max() > 1e-3 and a["translation"].abs().max() > 1e-2  # not trivially zero
    torch.testing.assert_close(b["euler"], a["euler"], rtol=1e-5, atol=1e-7)
    torch.testing.assert_close(b["translation"], a["translation"], rtol=1e-5, atol=1e-7)
    # the same units: loaded unchanged, nothing converted
    same_cfg, same = _model("model.rotation_unit=0.01")
    assert init_from_checkpoint(same, path, sections=same_cfg)["units_converted"] == {}
    assert torch.equal(same.head_rotation.net[-1][-1].weight, src.head_rotation.net[-1][-1].weight)


def test_fine_tuning_in_other_units_is_reported_and_trains(store, tmp_path):
    _, _, path = _checkpoint(tmp_path, "model.rotation_unit=0.01")
    run = tmp_path / "ft"
    run_training(load_sections("tiny", FAST + ["train.epochs=1", "model.rotation_unit=1.0"]),
                 TrainingRequest(run, stores=[store], val_sequences=[], init_from=path, progress=False))
    report = json.loads((run / "init_from.json").read_text())
    assert report["checkpoint"] == str(path)
    assert report["units_converted"]["rotation"] == {"from": 0.01, "to": 1.0, "scale": 0.01}


def test_another_motion_frame_is_refused_naming_both(store, tmp_path, capsys):
    _, _, path = _checkpoint(tmp_path)
    cfg, model = _model("data.motion_frame=native")
    with pytest.raises(ConfigError, match=r"data.motion_frame 'body', this config has 'native'"):
        init_from_checkpoint(model, path, sections=cfg)
    args = ["train", "tiny", "--store", str(store), "--out", str(tmp_path / "ft"), "--init-from", str(path),
            "--quiet", "--set", "data.motion_frame=native"]
    for s in FAST:
        args += ["--set", s]
    assert main(args) == 2
    line = one_line(capsys)
    assert "'body'" in line and "'native'" in line
    assert not (tmp_path / "ft").exists()  # refused before the run folder was touched
