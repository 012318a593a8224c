"""The driver-schedule unit's FMI variables: per-wheel torque and steering outputs.

The outputs are the schedules sampled at each communication point and held
over the step (FMI variability ``discrete``), which is what a master holds
for them: a schedule switching at a communication point is then exact.
"""

from __future__ import annotations

from fmu_common.ports import Port

MAX_WHEELS = 12

PORTS: list[Port] = [
    *(
        Port(f"wheel{i}.{signal}", "output", unit, f"Wheel {i} {desc}, sampled at each communication point", variability="discrete")
        for i in range(1, MAX_WHEELS + 1)
        for signal, unit, desc in (("torque", "N.m", "driving torque"), ("steer", "rad", "steering angle, positive to the left"))
    ),
    Port(
        "schedule", "parameter", "1",
        'Per-wheel schedules as JSON: {"wheels": [{"torque": {"times", "values", "interpolation"}, "steer": {...}}, ...]}',
        "", variability="fixed", type="String",
    ),
]

OUTPUT_NAMES = tuple(p.name for p in PORTS if p.causality == "output")
