"""`admbench.time_match.match_nearest`: the tie and tolerance rules every reader pairs streams by."""

from __future__ import annotations

import numpy as np

from admbench.time_match import match_nearest


def test_an_equal_distance_goes_to_the_earlier_sample():
    assert match_nearest(np.array([1.5, 2.5]), np.array([1.0, 2.0, 3.0]), 1.0).tolist() == [0, 1]
    # unsorted samples: the earlier time, not the earlier position
    assert match_nearest(np.array([15]), np.array([20, 10]), 10).tolist() == [1]


def test_among_equal_stamps_the_first_given_wins():
    assert match_nearest(np.array([5, 6]), np.array([9, 5, 5, 1]), 0).tolist() == [1, -1]


def test_the_tolerance_is_inclusive_and_nothing_beyond_it_matches():
    t = np.array([0, 100, 200], dtype=np.int64)
    assert match_nearest(np.array([-50, 150, 251]), t, 50.0).tolist() == [0, 1, -1]
    assert match_nearest(np.array([0.0, np.nan]), np.array([0.0]), 1.0).tolist() == [0, -1]


def test_no_samples_is_no_match():
    out = match_nearest(np.array([1.0, 2.0]), np.array([]), 5.0)
    assert out.tolist() == [-1, -1] and out.dtype == np.int64
