"""The CARLA-Loc reader's defaults, from its one declaration (`admbench.config.preprocess.CarlaLocReader`)."""

from __future__ import annotations

from admbench.config.preprocess import CarlaLocReader

TOWNS = ("Town01", "Town02", "Town03", "Town04", "Town05", "Town06", "Town07", "Town10HD")
#: The reader's options a caller leaves out.
READER = CarlaLocReader()
TEST_TOWNS = READER.test_towns
