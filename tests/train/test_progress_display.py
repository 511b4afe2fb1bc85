"""The training progress display takes steps that did not read the loss (loss=None) on a terminal and off one."""

from __future__ import annotations

import logging
import sys

from admbench.train import trainer


def test_steps_without_a_loss_show_the_last_one_off_a_terminal(caplog, monkeypatch):
    bar = trainer._progress(5, "epoch 1/1", enabled=True, every_s=0.0)
    with caplog.at_level(logging.INFO, logger=trainer.log.name):
        bar.update(None, 3.0)    # before any loss was read: NaN, not a formatting error
        bar.update(0.25, 3.0)
        bar.update(None, 3.0)
    bar.close()
    lines = [r.getMessage() for r in caplog.records]
    assert lines == ["epoch 1/1: step 1/5, loss nan, 3.0 samples/s", "epoch 1/1: step 2/5, loss 0.2500, 3.0 samples/s",
                     "epoch 1/1: step 3/5, loss 0.2500, 3.0 samples/s"]


def test_steps_without_a_loss_on_a_terminal(monkeypatch):
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    bar = trainer._progress(3, "epoch 1/1", enabled=True)
    bar.update(None, 1.0)
    bar.update(0.5, 1.0)
    bar.update(None, 1.0)
    assert bar._p.tasks[0].fields["loss"] == 0.5
    bar.close()
