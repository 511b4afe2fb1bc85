"""What a prediction is made from: its request (checkpoint identity, stores, sequences, degradation), whose
``identity`` decides whether a rerun may reuse a prediction folder (`admbench.predict.folder.prepare`)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from admbench.digests import canonical_json_sha256, file_sha256


def config_sha256(cfg: dict[str, Any]) -> str:
    """SHA-256 of a config, independent of key order."""
    return canonical_json_sha256(cfg)


def checkpoint_identity(path: Path, ckpt: dict[str, Any]) -> dict[str, Any]:
    """Which checkpoint a prediction used: path, epoch, step, content hash, size and config hash."""
    path = Path(path).resolve()
    return {"path": str(path), "epoch": int(ckpt.get("epoch", -1)), "step": int(ckpt.get("step", -1)),
            "sha256": file_sha256(path), "bytes": path.stat().st_size,
            "config_sha256": config_sha256(ckpt.get("config") or {})}


def store_sequences(data) -> tuple[list[str], list[dict[str, Any]]]:
    """The dataset's sequences in order, and per store its path, dataset (its pose frame convention, for plots)
    and each predicted sequence's content hash."""
    names = [name for _, name in data.sequence_names]
    stores: list[dict[str, Any]] = []
    for si in range(len(data.paths)):
        store = data.store(si)
        stores.append({"path": str(Path(store.path).resolve()), "dataset": store.attrs.get("dataset"),
                       "content_hash": {name: store[name].attrs.get("content_hash")
                                        for i, name in data.sequence_names if i == si}})
    return names, stores


def prediction_request(checkpoint: Path, ckpt: dict[str, Any], data, degrade: Sequence[str],
                       degrade_span: int | None) -> dict[str, Any]:
    """The request a prediction folder's marker names; its ``identity`` decides whether a rerun may reuse it."""
    ident = checkpoint_identity(checkpoint, ckpt)
    names, stores = store_sequences(data)
    content = {}
    for store in stores:   # a store written without content hashes is known by its path instead
        for name, digest in store["content_hash"].items():
            content[name] = digest or f"path:{store['path']}"
    degrade = [str(d) for d in degrade]
    return {"checkpoint": ident, "sequences": names, "stores": stores, "degrade": degrade,
            "degrade_span": degrade_span,
            "identity": {"checkpoint_sha256": ident["sha256"], "sequences": names, "store_content": content,
                         "degrade": degrade, "degrade_span": degrade_span}}
