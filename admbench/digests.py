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
