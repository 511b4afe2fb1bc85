"""A fast seeded subset of the fuzzer: every input kind, two generic mutations each (all generic mutations across
kinds) plus one input per other mutation or scenario of a kind (YAML for results specs, MCAP and ROS1 chunks and
bombs for bags, claims and names for store metadata; links, outputs on or inside inputs, path-like names and odd
environments where a kind has what they need), must end in a correct result or one clear error line naming the
file; never a traceback, a damaged result or a write outside the command's outputs.

Inputs that admbench mishandles today are in `KNOWN`: strict xfails, so a fix makes the suite fail until its entry
is removed. The long run is `scripts/fuzz.py --budget SECONDS`; both share tests/fuzz/harness.py and kinds.py.
"""

from __future__ import annotations

import dataclasses

import pytest

from tests.fuzz.harness import ALL, Fuzzer, plan
from tests.fuzz.kinds import KINDS
from tests.fuzz.mutations import GENERIC
from tests.fuzz.scenarios import SCENARIOS

CASES = plan(seed=0, per_kind=2, every_mutation=True)

#: (kind, mutation) of the subset that fails today, and how (fixes belong in admbench/, then the entry goes).
KNOWN: dict[tuple[str, str], str] = {}


def _param(kind: str, mutation: str, seed: int):
    marks = [pytest.mark.xfail(strict=True, reason=KNOWN[kind, mutation])] if (kind, mutation) in KNOWN else []
    return pytest.param(kind, mutation, seed, marks=marks, id=f"{kind}-{mutation}-{seed}")


@pytest.fixture(scope="module")
def fuzzer(tmp_path_factory):
    return Fuzzer(tmp_path_factory.mktemp("fuzz"), time_limit=120.0)


def test_subset_covers_every_kind_and_mutation():
    assert {kind for kind, _, _ in CASES} == set(KINDS)
    assert {mutation for _, mutation, _ in CASES} == set(ALL)
    for name, kind in KINDS.items():
        tried = {m for k, m, _ in CASES if k == name}
        assert set(kind.mutations) <= set(ALL) and tried <= set(kind.mutations), name
        assert {m for m in kind.mutations if m not in GENERIC} <= tried, name
        assert kind.outputs, f"{name}: no outputs, every write would be unsafe"
    assert set(KNOWN) <= {(k, m) for k, m, _ in CASES}, "a KNOWN entry the subset does not try"


def test_scenarios_have_what_they_need():
    for name, kind in KINDS.items():
        used = set(kind.mutations) & set(SCENARIOS)
        if used - {"path_name", "env_columns", "env_mplbackend", "env_ascii"}:
            assert kind.inputs, name
        if "subdir_link" in used:
            assert kind.prior and kind.subdirs, name
        if "path_name" in used:
            assert kind.name_arg, name
        if "env_mplbackend" in used:
            assert kind.plot_argv is not None, name


@pytest.mark.parametrize("kind, mutation, seed", [_param(*c) for c in CASES])
def test_mutated_input_is_handled(fuzzer, kind, mutation, seed):
    result = fuzzer.run(KINDS[kind], mutation, seed)
    assert result.outcome in ("clean", "clear_error"), f"{result.outcome}: {result.detail}"


class _Crashing(list):
    """A command line that `main` cannot even iterate: an exception that escapes it."""

    def __iter__(self):
        raise IndexError("the fuzzer's own crash")


def test_harness_reports_what_it_must_catch(fuzzer):
    """The classifier itself: silent damage, an unclear message, an escaped exception, a write outside the outputs
    and a write into an input are caught."""
    poses = KINDS["kitti_prediction"]
    assert fuzzer.run(poses, "reorder_lines", 0).outcome == "clean"  # two swapped poses: still a valid file
    damaged = dataclasses.replace(poses, damage=lambda ws: "always wrong")
    result = fuzzer.run(damaged, "reorder_lines", 0)
    assert result.outcome == "silent_damage" and result.detail == "always wrong"
    unnamed = dataclasses.replace(poses, names=("no-such-name",))
    assert fuzzer.run(unnamed, "empty", 0).outcome == "unclear_error"
    crashing = dataclasses.replace(poses, argv=lambda ws: _Crashing(["eval"]))
    result = fuzzer.run(crashing, "empty", 0)
    assert result.outcome == "traceback" and "IndexError" in result.detail
    elsewhere = dataclasses.replace(poses, outputs=("results-elsewhere.json",))  # results.json is not an output
    result = fuzzer.run(elsewhere, "reorder_lines", 0)
    assert result.outcome == "unsafe" and "created ws/results.json" in result.detail
    into_input = dataclasses.replace(poses, inputs=(".",), new_inside=False)  # the output lies inside an input
    result = fuzzer.run(into_input, "reorder_lines", 0)
    assert result.outcome == "unsafe" and "(an input)" in result.detail


def test_judge_refusals_and_bombs(tmp_path):
    """An exit 0 where the scenario says the input must be refused is damage; memory growth past the limit is a
    bomb that went off, whatever the exit."""
    from tests.fuzz.harness import MEMORY_LIMIT, Case, _judge

    case = Case.of(KINDS["kitti_prediction"], tmp_path / "ws", tmp_path / "outside")
    case.refuse = "--name '../x' is not a name"
    assert _judge(case, 0, "", None, 0) == ("silent_damage", "exit 0 although --name '../x' is not a name")
    outcome, detail = _judge(case, 2, "error: kitti/00.txt: refused\n", None, MEMORY_LIMIT + (1 << 20))
    assert outcome == "traceback" and detail.startswith("memory:")
    assert _judge(case, 2, "error: kitti/00.txt: refused\n", None, 0)[0] == "clear_error"
