"""`admbench.cli.vocabulary` list parsing: every command reads comma lists the same way."""

from __future__ import annotations

from admbench.cli.vocabulary import comma_list, parse_sequences, split_option


def test_comma_lists_flatten_repeated_options_and_keep_repeats():
    assert comma_list(["a, b", "c,,a"], None, " d ") == ["a", "b", "c", "a", "d"]
    assert comma_list(None) == [] and comma_list("") == []


def test_sequences_drop_repeats_and_nothing_is_none():
    assert parse_sequences("05,07", ["07, 10"]) == ["05", "07", "10"]
    assert parse_sequences(None, " , ") is None


def test_a_split_given_empty_is_no_sequences_and_not_given_is_none():
    assert split_option(None) is None
    assert split_option("") == [] and split_option(" , ") == []
    assert split_option("00,01,00") == ["00", "01"]
