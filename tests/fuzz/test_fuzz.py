"""A fast seeded subset of the fuzzer: every input kind, two mutations each (all generic mutations across kinds)
plus one input per format-specific mutation of a kind (YAML for results specs, MCAP for bags), must end in a
correct result or one clear error line naming the file; never a traceback or a damaged result.

The long run is `scripts/fuzz.py --budget SECONDS`; both share tests/fuzz/harness.py and kinds.py.
"""

from __future__ import annotations

import dataclasses

import pytest

from tests.fuzz.harness import Fuzzer, plan
from tests.fuzz.kinds import KINDS

CASES = plan(seed=0, per_kind=2, every_mutation=True)


@pytest.fixture(scope="module")
def fuzzer(tmp_path_factory):
    return Fuzzer(tmp_path_factory.mktemp("fuzz"), time_limit=120.0)


def test_subset_covers_every_kind_and_mutation():
    from tests.fuzz.mutations import GENERIC, MUTATIONS

    assert {kind for kind, _, _ in CASES} == set(KINDS)
    assert {mutation for _, mutation, _ in CASES} == set(MUTATIONS)
    for name, kind in KINDS.items():
        tried = {m for k, m, _ in CASES if k == name}
        assert set(kind.mutations) <= set(MUTATIONS) and tried <= set(kind.mutations), name
        assert {m for m in kind.mutations if m not in GENERIC} <= tried, name


@pytest.mark.parametrize("kind, mutation, seed", CASES, ids=[f"{k}-{m}-{s}" for k, m, s in CASES])
def test_mutated_input_is_handled(fuzzer, kind, mutation, seed):
    result = fuzzer.run(KINDS[kind], mutation, seed)
    assert result.outcome in ("clean", "clear_error"), f"{result.outcome}: {result.detail}"


def test_harness_reports_what_it_must_catch(fuzzer):
    """The classifier itself: silent damage, an unclear message and an escaped exception are caught."""
    poses = KINDS["kitti_prediction"]
    assert fuzzer.run(poses, "reorder_lines", 0).outcome == "clean"  # two swapped poses: still a valid file
    damaged = dataclasses.replace(poses, damage=lambda ws: "always wrong")
    result = fuzzer.run(damaged, "reorder_lines", 0)
    assert result.outcome == "silent_damage" and result.detail == "always wrong"
    unnamed = dataclasses.replace(poses, names=("no-such-name",))
    assert fuzzer.run(unnamed, "empty", 0).outcome == "unclear_error"
    crashing = dataclasses.replace(poses, argv=lambda ws: [][0])
    result = fuzzer.run(crashing, "empty", 0)
    assert result.outcome == "traceback" and "IndexError" in result.detail
