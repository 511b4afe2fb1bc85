"""Every sensor fault: what a bad sensor gives, on the store's raw arrays, before normalisation.

One system, two ways of drawing its randomness:

- ``SENSOR=KIND[:LEVEL]`` on a window (`grammar`: the spelling and `KINDS`; `window`: `Degradation`, its
  operations, the spans of ``predict --degrade``): training's ``data.augment.degrade`` and ``predict
  --degrade``, drawn from the window's generator.
- the benchmark's conditions (`conditions`: the registry, severities, levels, masks, versions; `context`: the
  `SequenceContext` they read), each a fault named ``SENSOR=KIND`` too (``camera-dark`` is ``rgb=dark``),
  drawn per (seed, condition, sequence, frame) so that every method sees the same data.

The operations of both live in one module per sensor (`camera`, `lidar`, `imu`, `radar`); ``rgb=dark`` and
``camera-dark`` are the same one. Where the two used to have a fault of the same name doing different things,
they are two kinds now, e.g. ``imu=bias`` (a constant offset on all axes) and ``imu=bias_direction`` (the
``imu-bias`` condition: a random direction per sequence). docs/benchmark.md lists them side by side.

`grammar` imports nothing above the ground floor (the config checks specs where a file is read); the rest sits
above `preprocess` (a LiDAR condition recomputes normals with `admbench.preprocess.transforms.normals`).
Nothing is imported here, so reading the grammar loads no operation.
"""
