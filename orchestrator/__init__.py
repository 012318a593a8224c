"""Configuration, co-simulation master, reference solver and command line of rover-cosim."""
