"""Which figures a run draws (``rover-cosim run --figures``) and from how many samples, apart from the
plotting, so that what runs without figures never imports matplotlib."""

from __future__ import annotations

from ..cosim.results import RunResult

FIGURE_POINTS = 5000  # samples per signal drawn: more than a figure has pixel columns (see RunResult.from_file)

# the figures a user looks at first: these common ones, and every figure of the run's kind (terrain, steering, ride,
# drivetrain, suspension); every figure; or none
FIGURE_CHOICES = ("key", "all", "none")
# (the report's interactive charts add the yaw rate and the wheels' torques to these)
KEY_RUN_FIGURES = frozenset({"trajectory", "velocity", "wheel_load", "slip", "terrain_z"})  # terrain_z: on a terrain


def check_figure_choice(figures: str) -> str:
    """``figures`` if it is one of :data:`FIGURE_CHOICES`, else a ValueError naming them."""
    if figures not in FIGURE_CHOICES:
        raise ValueError(f"figures: expected one of {', '.join(FIGURE_CHOICES)}, got {figures!r}")
    return figures


def recorded_wheels(result: RunResult) -> int:
    """How many wheels a result records (its ``wheel<i>.Fx`` signals)."""
    return sum(1 for name in result.names() if name.startswith("wheel") and name.endswith(".Fx"))
