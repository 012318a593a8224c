"""The drivetrain's units: a motor with its gear per driven wheel, and the battery with its bus (model §13)."""
