"""Driver-schedule unit: the per-wheel torque and steering inputs as an FMU, for external FMI tools."""
