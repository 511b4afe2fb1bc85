"""The demo's KISS-ICP step reads back files an earlier step wrote: a damaged one is one error naming it."""

from __future__ import annotations

import pytest
import yaml

from admbench.baseline.demo_step import KissIcpDemo
from admbench.errors import InputError


def test_the_spec_gets_the_measured_row(tmp_path):
    spec = tmp_path / "results.yaml"
    spec.write_text(yaml.safe_dump({"spec_version": 1, "rows": []}))
    step = KissIcpDemo(tmp_path / "k", tmp_path / "c", ["05"], ["Town05"])
    step.add_to_spec(spec)
    row = yaml.safe_load(spec.read_text())["rows"][0]
    assert row["predictions"] == "k/trajectories" and row["sequences"] == {"05": "05", "07": "05", "10": "05"}


def test_a_damaged_spec_is_named(tmp_path):
    spec = tmp_path / "results.yaml"
    spec.write_text("rows: [unclosed\n")
    with pytest.raises(InputError, match=r"results.yaml: not valid YAML: .* at line \d+, column \d+"):
        KissIcpDemo(tmp_path / "k", tmp_path / "c", ["05"], ["Town05"]).add_to_spec(spec)
