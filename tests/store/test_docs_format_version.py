"""The data cards and the store docs name the store format version the code writes."""

import re
from pathlib import Path

from admbench.store.format import FORMAT_VERSION

REPO = Path(__file__).resolve().parents[2]


def test_every_format_version_named_in_the_docs_is_the_current_one():
    named = {}
    for path in [*sorted((REPO / "data_cards").glob("*.md")), REPO / "docs" / "store.md"]:
        for number in re.findall(r"format version (\d+)", path.read_text()):
            named.setdefault(path.name, set()).add(int(number))
    assert "kitti.md" in named and "store.md" in named, named
    assert all(versions == {FORMAT_VERSION} for versions in named.values()), named
