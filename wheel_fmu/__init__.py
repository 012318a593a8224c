"""Wheel-suspension unit of the rover: soil physics, unit dynamics and its FMU adapter."""
