"""Synthetic raw datasets in the real KITTI and CARLA-Loc on-disk layouts (seeded, ray-cast sensors)."""

from __future__ import annotations


def generate_kitti(out_dir, **kwargs) -> dict:
    """See :func:`admbench.synth.kitti.generate_kitti`."""
    from admbench.synth.kitti import generate_kitti as _gen

    return _gen(out_dir, **kwargs)


def generate_carla_loc(out_dir, **kwargs) -> dict:
    """See :func:`admbench.synth.carla_loc.generate_carla_loc`."""
    from admbench.synth.carla_loc import generate_carla_loc as _gen

    return _gen(out_dir, **kwargs)


__all__ = ["generate_kitti", "generate_carla_loc"]
