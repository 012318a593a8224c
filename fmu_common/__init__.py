"""FMI plumbing shared by the rover's pythonfmu units (port tables, state capture)."""
