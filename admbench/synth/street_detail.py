"""Street detail that makes scan matching well posed along the road: facade relief and kerb-side objects.

A street of flat facades parallel to the road constrains a scan matcher across the road and in
height, hardly along it: measured with the normals of a scan, the share of the information along
the driving direction was 0.04-0.10 on the plain synthetic street and ~0.18 on real KITTI seq 00.
Real streets break the facades up where the LiDAR sees them (its highest beam is +2°, so below
~2.5 m at 15 m range): pilasters, shop fronts, steps, doorways; and line the kerbs with signs,
bollards, bins and boxes. Each of those has faces across the road direction.

The detail is drawn from its own random stream (spawned from the world's without drawing from it),
so a world without detail is the plain street exactly, and adding detail moves nothing else.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from admbench.synth.world_meshes import BOX, PRISM, MeshParts, instances

TAG_BUILDING, TAG_POLE, TAG_OTHER = 1, 5, 3


@dataclass(frozen=True)
class Buildings:
    """Road-facing boxes of a street: centre (N, 3), heading, width along the road, depth, height, side (+1 left)."""

    centre: np.ndarray
    heading: np.ndarray
    width: np.ndarray
    depth: np.ndarray
    height: np.ndarray
    side: np.ndarray


def facade_relief(parts: MeshParts, rng: np.random.Generator, b: Buildings, spacing: float) -> None:
    """Pilasters and shop-front bays standing out of each road-facing facade, every ~``spacing`` m."""
    if spacing <= 0 or len(b.centre) == 0:
        return
    centres, sizes, headings = [], [], []
    for i in range(len(b.centre)):
        n = max(1, int(b.width[i] // spacing))
        x = (np.arange(n) + 0.5) / n * b.width[i] - b.width[i] / 2 + rng.uniform(-0.3, 0.3, n) * spacing
        x = np.clip(x, -b.width[i] / 2 + 0.6, b.width[i] / 2 - 0.6)
        w = rng.uniform(0.4, 2.5, n)                 # pilaster .. bay window
        out = rng.uniform(0.3, 1.2, n)               # m standing out of the facade, towards the road
        h = np.where(rng.random(n) < 0.5, b.height[i] + 1.0, rng.uniform(2.5, 4.0, n))
        y = -b.side[i] * (b.depth[i] / 2 + out / 2)  # the facade facing the road is at local -side*depth/2
        c, s = np.cos(b.heading[i]), np.sin(b.heading[i])
        base = b.centre[i, 2] - (b.height[i] + 1.0) / 2
        centres.append(np.c_[b.centre[i, 0] + c * x - s * y, b.centre[i, 1] + s * x + c * y, base + h / 2])
        sizes.append(np.c_[w, out, h])
        headings.append(np.full(n, b.heading[i]))
    centre, size, heading = np.concatenate(centres), np.concatenate(sizes), np.concatenate(headings)
    v, f = instances(BOX, size, heading, centre)
    colour = np.array([0.58, 0.54, 0.50]) * rng.uniform(0.8, 1.15, (len(centre), 1))
    parts.add(v, f, colour, rng.uniform(0.25, 0.6, len(centre)), TAG_BUILDING, texture=1, per_instance=12)


def kerb_objects(parts: MeshParts, rng: np.random.Generator, centre: np.ndarray, heading: np.ndarray,
                 ground: np.ndarray) -> None:
    """Signs, bollards, bins and utility boxes at the given kerb-side positions (one object each)."""
    n = len(centre)
    if n == 0:
        return
    kind = rng.integers(0, 3, n)                     # 0 post/sign, 1 bollard/bin (round), 2 utility box
    post = kind == 0
    if post.any():
        m = int(post.sum())
        hgt = rng.uniform(2.2, 3.2, m)
        base = np.c_[centre[post, :2], ground[post]]
        v, f = instances(PRISM, np.c_[np.full(m, 0.05), np.full(m, 0.05), hgt], heading[post], base)
        parts.add(v, f, np.tile([0.6, 0.6, 0.62], (m, 1)), np.full(m, 0.6), TAG_POLE, per_instance=len(PRISM[1]))
        plate = np.c_[rng.uniform(0.5, 0.9, m), np.full(m, 0.05), rng.uniform(0.5, 0.9, m)]
        turn = heading[post] + np.where(rng.random(m) < 0.5, 0.0, np.pi / 2)   # facing traffic or the side
        v, f = instances(BOX, plate, turn, np.c_[centre[post, :2], ground[post] + hgt - plate[:, 2] / 2])
        parts.add(v, f, rng.uniform(0.2, 0.9, (m, 3)), np.full(m, 0.9), TAG_POLE, per_instance=12)
    for k, template, faces in ((1, PRISM, len(PRISM[1])), (2, BOX, 12)):
        sel = kind == k
        m = int(sel.sum())
        if not m:
            continue
        if k == 1:
            r = rng.uniform(0.15, 0.4, m)
            size = np.c_[r, r, rng.uniform(0.8, 1.2, m)]
        else:
            size = np.c_[rng.uniform(0.5, 1.2, m), rng.uniform(0.3, 0.7, m), rng.uniform(0.9, 1.6, m)]
        base = np.c_[centre[sel, :2], ground[sel] + (0.0 if k == 1 else size[:, 2] / 2)]
        v, f = instances(template, size, heading[sel], base)
        parts.add(v, f, rng.uniform(0.2, 0.7, (m, 3)), rng.uniform(0.3, 0.6, m), TAG_OTHER, per_instance=faces)
