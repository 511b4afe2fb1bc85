"""A prediction whose rotations our reader admits (rounding within 1e-4) but evo's SO(3) check refuses:
one line naming the file and the sequence, exit 2, no traceback."""

from __future__ import annotations

from admbench.cli.main import main
from admbench.eval.trajectory_io import write_kitti
from tests.train.fake_store import curving_poses


def test_rotation_evo_refuses_is_a_clear_error(tmp_path, capsys):
    gt, _, _ = curving_poses(30, 0)
    pred = gt.copy()
    pred[5, :3, :3] *= 1 + 2e-5  # not orthonormal to evo's precision, within our reader's 1e-4
    (tmp_path / "pred").mkdir()
    (tmp_path / "gt").mkdir()
    write_kitti(tmp_path / "pred" / "00.txt", pred)
    write_kitti(tmp_path / "gt" / "00.txt", gt)
    assert main(["eval", str(tmp_path / "pred"), "--gt", str(tmp_path / "gt")]) == 2
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    assert str(tmp_path / "pred" / "00.txt") in err and "sequence '00'" in err and "evo refuses a rotation" in err
