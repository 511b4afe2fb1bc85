"""What training says to a person: the end-of-epoch line, progress off a terminal, a validation warning."""

from admbench.train.epoch_summary import describe_epoch


def test_epoch_line_names_each_figure_with_its_unit():
    record = {"epoch": 2, "step": 40, "loss": 0.123456, "loss/pose": 0.1, "samples_per_s": 8.46, "lr": 1e-4,
              "val/ate_raw_m": 2.104, "val/rpe_translation_m": 0.1234, "val/rpe_rotation_deg": 0.4567,
              "epoch_seconds": 12.34, "device": "cpu"}
    assert describe_epoch(record, 3) == ("epoch 2/3: loss 0.1235, 8.5 samples/s, val ATE 2.10 m, "
                                         "RPE 0.123 m / 0.457 deg")
    line = describe_epoch(record, detail=True)
    assert line.endswith("lr 0.0001, 12.3 s") and "{" not in line and line.startswith("epoch 2: ")


def test_missing_and_non_finite_figures_read_n_a():
    line = describe_epoch({"epoch": 1, "loss": float("nan"), "samples_per_s": 3.0, "val/ate_raw_m": None})
    assert line == "epoch 1: loss n/a, 3.0 samples/s, val ATE n/a m, RPE n/a m / n/a deg"


def test_a_long_epoch_off_a_terminal_logs_progress_lines(caplog):
    import logging

    from admbench.train.trainer import _progress

    with caplog.at_level(logging.INFO, logger="admbench.train.trainer"):
        bar = _progress(4, "epoch 1/2", enabled=True, every_s=0.0)   # pytest's stderr is not a terminal
        for step in range(4):
            bar.update(loss=0.5 - 0.1 * step, rate=8.0)
        bar.close()
        _progress(4, "epoch 2/2", enabled=False, every_s=0.0).update(loss=0.1, rate=8.0)
    lines = [r.getMessage() for r in caplog.records]
    assert lines == [f"epoch 1/2: step {k}/4, loss {0.5 - 0.1 * (k - 1):.4f}, 8.0 samples/s" for k in (1, 2, 3)] + [
        "epoch 1/2: 4/4 steps, loss 0.2000"]   # and the epoch's end, however short it was; nothing when disabled


def test_validation_on_the_sequences_it_trains_on_is_warned(tmp_path, caplog):
    import logging

    from admbench.train.run import warn_validation_on_training
    from tests.train.fake_store import make_fake_store

    store = make_fake_store(tmp_path / "s.zarr", {"a": "train", "b": "train"}, frames=8)
    other = make_fake_store(tmp_path / "o.zarr", {"a": "train"}, frames=8)
    with caplog.at_level(logging.WARNING, logger="admbench.train.run"):
        assert warn_validation_on_training([store], [store], None) == ["a", "b"]
        assert warn_validation_on_training([store], [store], ["b"]) == ["b"]
        assert warn_validation_on_training([store], [other], None) == []   # another store: other drives
    assert len(caplog.records) == 2 and "--val-sequences" in caplog.records[0].getMessage()


def test_too_few_windows_names_the_frames_and_what_a_window_needs(tmp_path, capsys):
    """A store too short for one batch: the error says how many frames each sequence has and a window needs."""
    from admbench.cli.main import main
    from tests.train.fake_store import make_fake_store

    store = make_fake_store(tmp_path / "s.zarr", {"a": "train"}, frames=8)
    assert main(["train", "tiny", "--store", str(store), "-o", str(tmp_path / "run"), "--epochs", "1", "-q",
                 "--set", "model.lidar_prior=none"]) != 0
    err = capsys.readouterr().err
    assert "a window needs 11 frames" in err and "a 8" in err, err
    assert not (tmp_path / "run").exists()   # a failed first start leaves nothing


def test_an_unknown_sequence_is_named_with_the_ones_the_store_holds(tmp_path):
    import pytest

    from admbench.errors import AdmbenchError
    from admbench.windows.dataset import WindowDataset
    from tests.train.fake_store import make_fake_store

    store = make_fake_store(tmp_path / "s.zarr", {"05": "test", "07": "test"}, frames=12)
    with pytest.raises(AdmbenchError, match=r"sequence\(s\) 5 not found in .* \(it holds 05, 07\)"):
        WindowDataset([store], ["imu"], window=2, sequences=["5"])
