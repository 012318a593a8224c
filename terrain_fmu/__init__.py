"""Terrain unit: the ground under the rover's wheels (SPEC §7) as an FMU."""
