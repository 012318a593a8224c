"""The applications: scenario and study files, run, sweep, compare, export, and the command line."""
