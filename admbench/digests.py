"""SHA-256 digests that outputs record: of a file's bytes, and of a JSON-able object in canonical form.

Ground floor: prediction folders, checkpoints' identities and the benchmark's cell fingerprints all name
what they were made from by these digests, so each is computed one way only.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any


def file_sha256(path: str | Path) -> str:
    """SHA-256 of a file's bytes (hex), read in 1 MiB blocks."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def canonical_json_sha256(obj: Any) -> str:
    """SHA-256 (hex) of ``obj`` as JSON with sorted keys (anything JSON cannot hold written as its ``str``):
    equal for equal content whatever the key order."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()


def code_digest(entries: tuple[str, ...], root: str | Path | None = None) -> str:
    """sha256 of admbench's code under ``entries`` (folders or files relative to the package, or to ``root``),
    docstrings and comments left out: Python files as their syntax tree, YAML files as their parsed content. What
    a measured figure or a benchmark cell depends on names its code by this, so a reworded docstring keeps it and a
    changed line of code does not."""
    import ast

    import yaml

    root = Path(root) if root is not None else Path(__file__).resolve().parent
    digest = hashlib.sha256()
    files: list[Path] = []
    for entry in entries:
        path = root / entry
        files.extend(sorted(p for p in path.rglob("*") if p.suffix in (".py", ".yaml")) if path.is_dir() else [path])
    for path in files:
        text = path.read_text(encoding="utf-8")
        if path.suffix == ".py":
            tree = ast.parse(text)
            for node in ast.walk(tree):
                body = getattr(node, "body", None)
                if isinstance(body, list) and body and isinstance(body[0], ast.Expr) \
                        and isinstance(getattr(body[0], "value", None), ast.Constant) \
                        and isinstance(body[0].value.value, str):
                    node.body = body[1:] or [ast.Pass()]
            canonical = ast.dump(tree)
        else:
            canonical = json.dumps(yaml.safe_load(text), sort_keys=True)
        digest.update(str(path.relative_to(root)).encode() + b"\0" + canonical.encode() + b"\0")
    return digest.hexdigest()
