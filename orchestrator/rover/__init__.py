"""The rover: configuration, topology (how chassis, wheels and driver connect), maneuvers, reference, static analysis, figures."""
