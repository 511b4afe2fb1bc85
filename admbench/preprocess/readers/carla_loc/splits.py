"""The paper's train / test split of CARLA-Loc, by town (test: Town05, train: every other), and its leak check."""

from __future__ import annotations

from collections.abc import Sequence

from admbench.preprocess.readers.carla_loc.options import TEST_TOWNS


def split_of(town: str, test_towns: Sequence[str] = TEST_TOWNS) -> str:
    return "test" if town in test_towns else "train"


def check_split_leakage(splits: dict[str, list[str]]) -> list[str]:
    """Problems if a town has sequences in more than one split (group names start with the town)."""
    seen: dict[str, set[str]] = {}
    for split, groups in splits.items():
        for g in groups:
            seen.setdefault(g.split("/")[0], set()).add(split)
    return [f"town {t} is in splits {', '.join(sorted(s))}" for t, s in sorted(seen.items()) if len(s) > 1]
