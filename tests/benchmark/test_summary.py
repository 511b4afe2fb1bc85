"""Resilience, corruption error and their means on a hand-made table (numbers worked out by hand)."""

from __future__ import annotations

import pytest

from admbench.benchmark import render, summary
from admbench.degrade.conditions import CLEAN

SEV = ["light", "heavy"]
NAMES = [CLEAN, "fog", "dark"]
#: method -> (condition, severity) -> error; "ref" is the reference, "cam" a camera-only method (fog n/a)
VALUES = {
    "ref": {(CLEAN, "-"): 2.0, ("fog", "light"): 4.0, ("fog", "heavy"): 8.0},
    "fused": {(CLEAN, "-"): 1.0, ("fog", "light"): 2.0, ("fog", "heavy"): 4.0,
              ("dark", "light"): 1.0, ("dark", "heavy"): 2.0},
    "cam": {(CLEAN, "-"): 3.0, ("dark", "light"): 6.0, ("dark", "heavy"): 12.0},
    "raw": {(CLEAN, "-"): 0.5},
}
UNAFFECTED = {("ref", "dark"), ("cam", "fog"), ("raw", "fog"), ("raw", "dark")}


def test_resilience_and_corruption_error_by_hand():
    assert summary.resilience(2.0, [4.0, 8.0]) == pytest.approx((0.5 + 0.25) / 2)
    assert summary.resilience(2.0, [2.0]) == 1.0
    assert summary.resilience(None, [1.0]) is None and summary.resilience(1.0, [None]) is None
    assert summary.corruption_error([2.0, 4.0], [4.0, 8.0]) == pytest.approx(0.5)
    assert summary.corruption_error([1.0], [None]) is None


def test_summary_is_over_the_conditions_a_method_sees():
    out = summary.summarise(VALUES, NAMES, SEV, "ref", UNAFFECTED, clean_only={"raw"})
    ref, fused, cam = out["ref"], out["fused"], out["cam"]
    # the reference: fog (2/4 + 2/8)/2 = 0.375; dark does not touch it: n/a, and its means are over fog alone
    assert ref["rr"] == {"fog": pytest.approx(0.375), "dark": None}
    assert ref["ce"] == {"fog": 1.0, "dark": None}
    assert ref["mRR"] == pytest.approx(0.375) and ref["mCE"] == 1.0 and ref["mRR_n"] == 1
    # fused: fog RR (1/2 + 1/4)/2, CE (2+4)/(4+8); dark RR (1 + 1/2)/2, CE (1+2)/(2+2) (the ref's clean twice:
    # its input there is the clean one)
    assert fused["rr"]["fog"] == pytest.approx(0.375) and fused["ce"]["fog"] == pytest.approx(0.5)
    assert fused["rr"]["dark"] == pytest.approx(0.75) and fused["ce"]["dark"] == pytest.approx(0.75)
    assert fused["mCE"] == pytest.approx(0.625) and fused["mRR"] == pytest.approx(0.5625)
    assert (fused["mRR_n"], fused["mCE_n"], fused["conditions"]) == (2, 2, 2)
    # camera-only: fog does not touch it (n/a, not a free RR of 1); dark against the ref's clean twice
    assert cam["rr"]["fog"] is None and cam["ce"]["fog"] is None
    assert cam["ce"]["dark"] == pytest.approx((6 + 12) / (2 + 2))
    assert cam["mRR"] == pytest.approx((3 / 6 + 3 / 12) / 2) and cam["mRR_n"] == 1
    # a clean-only row has neither
    assert out["raw"]["mRR"] is None and out["raw"]["mCE"] is None and out["raw"]["mRR_n"] == 0


def test_a_method_that_reads_no_sensor_gets_no_resilience():
    """Constant velocity sees no condition: mRR n/a, not 1.00."""
    values = {"cv": {(CLEAN, "-"): 9.0}}
    out = summary.summarise(values, NAMES, SEV, None, {("cv", "fog"), ("cv", "dark")})
    assert out["cv"]["mRR"] is None and out["cv"]["mRR_n"] == 0


def test_a_missing_cell_leaves_the_mean_undefined_not_optimistic():
    values = {m: dict(v) for m, v in VALUES.items()}
    del values["fused"][("dark", "heavy")]
    out = summary.summarise(values, NAMES, SEV, "ref", UNAFFECTED)
    assert out["fused"]["rr"]["dark"] is None and out["fused"]["mRR"] is None
    assert out["fused"]["ce"]["fog"] == pytest.approx(0.5)


def test_aggregate_over_seeds():
    """A cell over replicates is `seed_sets.aggregate` (std 0 for one value); the tables show no ± for one."""
    agg = summary.over_replicates([1.0, 2.0, 3.0])
    assert agg == {"mean": 2.0, "std": pytest.approx(1.0), "n": 3}
    assert summary.over_replicates([4.0]) == {"mean": 4.0, "std": 0.0, "n": 1}
    assert summary.over_replicates([None, float("nan")]) == {"mean": None, "std": None, "n": 0}
    report = {"status": {"m": {}}, "cells": {"m": {"clean/-": {"t_rel": {"mean": 4.0, "std": 0.0, "n": 1},
                                                               "ate": {"mean": 2.0, "std": 0.5, "n": 2}}}}}
    assert render.cell_text(report, "m", ("clean", "-"), "t_rel") == "4.00"
    assert render.cell_text(report, "m", ("clean", "-"), "ate") == "2.00 ± 0.50"
