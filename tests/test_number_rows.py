"""`admbench.number_rows.read_times`: preprocessing and eval refuse a bad times file with the same message."""

from __future__ import annotations

import pytest

from admbench.errors import InputError
from admbench.eval.frame_times import read_times as eval_times
from admbench.preprocess.readers.kitti_text import check_times


@pytest.mark.parametrize("text, problem", [
    ("0.0\nzero\n", "line 2: not a number: 'zero' (a time in seconds)"),
    ("0.0\nnan\n", "line 2: NaN or infinite value (a time in seconds)"),
    ("0.0\n0.1 0.2\n", "line 2: 2 numbers, expected 1 (a time in seconds)"),
    ("0.0\n\n0.2\n", "line 2: 0 numbers, expected 1 (a time in seconds)"),
    ("\n\n", "empty file (no a time in seconds)"),
])
def test_both_readers_name_the_same_problem(tmp_path, text, problem):
    path = tmp_path / "times.txt"
    path.write_text(text)
    for read in (check_times, eval_times):
        with pytest.raises(InputError, match=r"times.txt[,:] " + problem.replace("(", r"\(").replace(")", r"\)")):
            read(path)


def test_each_keeps_its_own_checks(tmp_path):
    path = tmp_path / "times.txt"
    path.write_text("1.7e9\n1.6e9\n\n")
    with pytest.raises(InputError, match="outside 0..1e"):
        check_times(path)           # KITTI times count from the sequence start
    with pytest.raises(InputError, match="not strictly increasing"):
        eval_times(path)            # an estimate's times may be Unix seconds, but must increase
