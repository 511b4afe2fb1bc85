"""Streaming inference (cached encoder features) equals window inference."""

from __future__ import annotations

import pytest
import torch

from admbench.models import SENSOR_SETS, ADMFusion, StreamingADMFusion


@pytest.mark.parametrize("set_name", ["LIO", "RLVIO"])
def test_streaming_equals_window(set_name, make_config, make_batch):
    torch.manual_seed(0)
    sensors = SENSOR_SETS[set_name]
    model = ADMFusion(make_config(sensors=set_name)).eval()
    t = 3
    seq = make_batch(sensors, b=2, t=t + 2, seed=5)  # 6 frames: windows [0..3], [1..4], [2..5]
    seq["valid"]["imu"][1, 2] = False
    stream = StreamingADMFusion(model, window=t)
    results = []
    for k in range(t + 3):
        frame = {s: seq[s][:, k] for s in sensors if s != "imu"}
        if k > 0:
            frame["imu"] = seq["imu"][:, k - 1]
            frame["valid"] = {s: seq["valid"][s][:, k - 1] for s in sensors}
        else:
            frame["imu"] = torch.zeros(2, 16, 6)
        results.append(stream.push(frame))
    assert results[0] is None
    assert results[1]["translation"].shape == (2, 1, 3)  # partial window while filling up
    for start in range(3):
        window = {s: seq[s][:, start:start + t + 1] for s in sensors if s != "imu"}
        window["imu"] = seq["imu"][:, start:start + t]
        window["valid"] = {s: seq["valid"][s][:, start:start + t] for s in sensors}
        with torch.no_grad():
            expected = model(window)
        got = results[start + t]
        for key in ("translation", "euler"):
            torch.testing.assert_close(got[key], expected[key], atol=1e-5, rtol=1e-4)
        for branch in ("translation", "rotation"):
            torch.testing.assert_close(got["weights"][branch], expected["weights"][branch], atol=1e-5, rtol=1e-4)


def test_streaming_encodes_each_frame_once(make_config, make_batch):
    model = ADMFusion(make_config(sensors="LIO")).eval()
    calls = []
    model.encoders["lidar"].normal_stream.register_forward_hook(lambda m, i, o: calls.append(i[0].shape[0]))
    stream = StreamingADMFusion(model, window=4)
    seq = make_batch(["lidar", "imu"], b=1, t=6)
    for k in range(7):
        stream.push({"lidar": seq["lidar"][:, k], "imu": seq["imu"][:, max(k - 1, 0)]})
    assert calls == [1] * 7
