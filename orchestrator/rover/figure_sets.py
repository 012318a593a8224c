"""Which figures a run draws (``rover-cosim run --figures``), apart from the plotting so that the command line
can offer the choice without importing matplotlib."""

from __future__ import annotations

# the figures a user looks at first: these common ones, and every figure of the run's kind (terrain, steering, ride,
# drivetrain, suspension); every figure; or none
FIGURE_CHOICES = ("key", "all", "none")
KEY_RUN_FIGURES = frozenset({"trajectory", "velocity", "yaw", "wheel_load", "slip", "inputs", "terrain_z"})  # terrain_z: on a terrain


def check_figure_choice(figures: str) -> str:
    """``figures`` if it is one of :data:`FIGURE_CHOICES`, else a ValueError naming them."""
    if figures not in FIGURE_CHOICES:
        raise ValueError(f"figures: expected one of {', '.join(FIGURE_CHOICES)}, got {figures!r}")
    return figures
