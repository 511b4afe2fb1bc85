"""Fingerprint what a demo folder holds, to show that a change of code leaves its outputs as they were.

    python scripts/fingerprint_outputs.py DEMO_FOLDER > before.json   # at the old commit
    python scripts/fingerprint_outputs.py DEMO_FOLDER > after.json    # at the new one
    python scripts/fingerprint_outputs.py --compare before.json after.json

Stores are compared file by file (bytes; the provenance record's times and paths excepted), checkpoints tensor
by tensor, trajectories and tables byte for byte (KISS-ICP's to 1e-9 m), and a freshly built model of each bundled
config (seed 0) tensor by tensor.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

#: Store metadata keys whose values name the moment or the place a store was made, not its content.
_VOLATILE = {"created", "created_at", "finished_at", "started_at", "hostname", "host", "path", "source", "raw_root",
             "seconds", "wall_s", "python", "admbench_version", "git_commit", "time", "root"}


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _scrub(value):
    if isinstance(value, dict):
        return {k: ("<volatile>" if k in _VOLATILE else _scrub(v)) for k, v in sorted(value.items())}
    if isinstance(value, list):
        return [_scrub(v) for v in value]
    return value


def _file_digest(path: Path) -> str:
    if path.name == "zarr.json" or path.suffix == ".json":
        try:
            return _sha(json.dumps(_scrub(json.loads(path.read_text())), sort_keys=True).encode())
        except ValueError:
            pass
    return _sha(path.read_bytes())


def stores(folder: Path) -> dict[str, str]:
    out = {}
    for store in sorted(folder.rglob("*.zarr")):
        if not store.is_dir() or any(p.suffix == ".zarr" for p in store.parents):
            continue
        for f in sorted(p for p in store.rglob("*") if p.is_file() and ".lock" not in p.name):
            out[str(f.relative_to(folder))] = _file_digest(f)
    return out


def checkpoints(folder: Path) -> dict[str, str]:
    import torch

    out = {}
    for ckpt in sorted(folder.rglob("checkpoints/*.pt")):
        state = torch.load(ckpt, map_location="cpu", weights_only=False)
        model = state.get("model", {})
        for name in sorted(model):
            out[f"{ckpt.relative_to(folder)}::{name}"] = _sha(model[name].detach().contiguous().numpy().tobytes())
    return out


def texts(folder: Path) -> dict[str, str]:
    out = {}
    for f in sorted(folder.rglob("*")):
        if f.is_file() and f.suffix in {".txt", ".md", ".tex", ".csv"} and "raw" not in f.relative_to(folder).parts:
            if "trajectories" in f.parts and any(part.startswith("kiss_icp") for part in f.parts):
                # KISS-ICP's threaded reductions differ between two runs of one build in the 14th digit
                import numpy as np

                out[str(f.relative_to(folder))] = _sha(np.round(np.loadtxt(f, ndmin=2), 9).tobytes())
            elif "trajectories" in f.parts or "ground_truth" in f.parts or "tables" in f.parts:
                out[str(f.relative_to(folder))] = _sha(f.read_bytes())
    return out


def fresh_models() -> dict[str, str]:
    import torch

    from admbench.config import load_sections
    from admbench.models.build import model_from_config

    out = {}
    for name in ("tiny", "paper"):
        torch.manual_seed(0)
        model, _ = model_from_config(load_sections(name))
        for key, value in sorted(model.state_dict().items()):
            out[f"{name}::{key}"] = _sha(value.detach().contiguous().numpy().tobytes())
    return out


def compare(a: dict, b: dict) -> int:
    bad = 0
    for part in sorted(set(a) | set(b)):
        x, y = a.get(part, {}), b.get(part, {})
        differ = sorted(k for k in set(x) | set(y) if x.get(k) != y.get(k))
        print(f"{part}: {len(x)} vs {len(y)} entries, {len(differ)} differ")
        for k in differ[:20]:
            print(f"  {k}: {'missing' if k not in x else x[k][:12]} -> {'missing' if k not in y else y[k][:12]}")
        bad += len(differ)
    return 1 if bad else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", nargs="?", type=Path)
    parser.add_argument("--compare", nargs=2, type=Path, metavar=("BEFORE", "AFTER"))
    args = parser.parse_args()
    if args.compare:
        return compare(*(json.loads(p.read_text()) for p in args.compare))
    folder = args.folder
    record = {"stores": stores(folder), "checkpoints": checkpoints(folder), "outputs": texts(folder),
              "fresh_models": fresh_models()}
    json.dump(record, sys.stdout, indent=1, sort_keys=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
