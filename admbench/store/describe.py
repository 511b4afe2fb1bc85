"""What a store holds, as text: `admbench inspect STORE` prints `describe_store`."""

from __future__ import annotations

from pathlib import Path


def _fmt(values, digits: int = 4) -> str:
    return "[" + ", ".join(f"{v:.{digits}g}" for v in values) + "]"


def describe_store(path: str | Path) -> str:
    """Human-readable listing: sequences, arrays, shapes, dtypes, chunking, statistics, validity, provenance."""
    import numpy as np

    from admbench.store import StoreError, open_store
    from admbench.store.schema import VALID_ARRAY

    path = Path(path)
    store = open_store(path, allow_incomplete=True, verify=False)  # damage is reported by --check, not here
    a = store.attrs
    lines = [f"{path}: admbench_format {a.get('admbench_format')}, dataset {a.get('dataset')}, "
             f"{'complete' if store.complete else 'INCOMPLETE'}"]
    for name in store.sequences():
        seq = store[name]
        lines.append(f"sequence {name}: {len(seq)} frames")
        for arr_name, arr in sorted(seq.arrays.items()):
            shards = f", shards {arr.shards}" if arr.shards else ""
            lines.append(f"  {arr_name:12s} {str(tuple(arr.shape)):22s} {str(arr.dtype):8s} "
                         f"chunks {arr.chunks}{shards}")
        try:
            valid = seq.read("frame_valid")
            line = f"  valid frames {int(valid.sum())}/{len(valid)}"
            for stream, valid_array in VALID_ARRAY.items():   # the store schema's order: frame streams, then IMU
                if valid_array in seq:
                    what = "IMU windows" if stream == "imu" else f"{stream} frames"
                    line += f", valid {what} {int(np.sum(seq.read(valid_array)))}/{len(valid)}"
        except StoreError as exc:
            line = f"  validity unreadable: {exc}"
        if seq.attrs.get("imu_source"):
            line += f" (IMU source {seq.attrs['imu_source']})"
        lines.append(line)
        for k, reason in list(seq.attrs.get("invalid_frames", {}).items())[:5]:
            lines.append(f"  invalid frame {k}: {reason}")
    for stream, st in store.statistics.items():
        lines.append(f"statistics {stream}: mean {_fmt(st['mean'])} std {_fmt(st['std'])}")
    summary = a.get("summary", {})
    if "lidar_filled_fraction" in summary:
        lines.append(f"lidar: {100 * summary['lidar_filled_fraction']:.1f}% pixels filled, "
                     f"{100 * summary['lidar_points_kept_fraction']:.1f}% points kept")
    prov = a.get("provenance", {})
    lines.append(f"provenance: admbench {prov.get('admbench_version')}, licence {prov.get('licence', 'n/a')}")
    for seq_name, src in (prov.get("source") or {}).items():
        lines.append(f"  {seq_name}: {src}")
    lines.append(f"params: {a.get('params')}")
    return "\n".join(lines)
