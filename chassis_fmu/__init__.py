"""Chassis of the rover: rigid-body dynamics and its FMU adapter."""
