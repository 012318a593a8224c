"""The suspension controller's FMI variables (model §9, §14).

Per wheel: inputs the hub's vertical speed (the body at that corner), the unsprung mass' vertical
speed and the suspension's compression; outputs the damping command and the actuator command. The
body's heave speed, attitude and rates and the ground's grades come in for the active laws (all 0
until a master sets them: level ground, the body at rest). The law is an Integer parameter, its index
in :data:`LAW_NAMES` (0 passive, 1 skyhook, 2 skyhook_continuous, 3 groundhook, 4 hybrid,
5 active_skyhook, 6 levelling, 7 active_skyhook_levelling), so tools that drop String parameters
still set it. The commands are ``discrete``: sampled at each communication point and held over the
step, as a controller commands at its rate.
"""

from __future__ import annotations

from fmu_common.ports import Port

from .active import ACTIVE_LAWS
from .laws import LAWS

MAX_WHEELS = 12
LAW_NAMES = (*LAWS, *ACTIVE_LAWS)
LAW_PARAMETERS = ("c_min", "c_max", "c_sky", "c_ground", "alpha")
ACTIVE_PARAMETERS = ("sky_damping_ratio", "damper_relief", "levelling_bandwidth", "levelling_gain", "target_pitch", "target_roll",
                     "force_max", "bump_travel", "rebound_travel")
BODY_INPUTS = {
    "heave_rate": ("m/s", "Body heave speed, up positive (the chassis' vz)"),
    "pitch": ("rad", "Body pitch relative to the ground plane, nose down positive"),
    "roll": ("rad", "Body roll relative to the ground plane, left side up positive"),
    "pitch_rate": ("rad/s", "Body pitch rate"),
    "roll_rate": ("rad/s", "Body roll rate"),
    "grade_pitch": ("rad", "Ground plane's pitch against gravity (model §7; 0: level ground)"),
    "grade_roll": ("rad", "Ground plane's roll against gravity (model §7; 0: level ground)"),
}
BODY_PARAMETERS = {
    "sprung_mass": ("kg", "Sprung mass m_s", 4000.0),
    "I_xx": ("kg.m2", "Sprung mass' roll inertia", 6480.0),
    "I_yy": ("kg.m2", "Sprung mass' pitch inertia", 12253.3),
}
WHEEL_PARAMETERS = {
    "passive_damping": ("N.s/m", "suspension's own c_s, the passive law's command", 5027.0),
    "stiffness": ("N/m", "suspension stiffness k_s, for the active laws' gains", 37899.0),
    "x": ("m", "hub position ahead of the CoG", 0.0),
    "y": ("m", "hub position left of the CoG", 0.0),
}
_ACTIVE_DESCRIPTIONS = {
    "sky_damping_ratio": ("1", "Active skyhook: damping ratio of the body's heave, pitch and roll to the sky", 1.0),
    "damper_relief": ("1", "Active skyhook: share of each passive damper's force the actuator takes over, in [0, 1]", 0.8),
    "levelling_bandwidth": ("Hz", "Levelling: rate of the attitude error's integral part, over 2 pi", 0.2),
    "levelling_gain": ("1", "Levelling: proportional part, in the mode's suspension stiffness per rad", 0.0),
    "target_pitch": ("rad", "Levelling: the body's pitch against gravity it holds", 0.0),
    "target_roll": ("rad", "Levelling: the body's roll against gravity it holds", 0.0),
    "force_max": ("N", "The actuators' force limit: the levelling's integral holds at it", 1e30),
    "bump_travel": ("m", "Bump travel: the levelling's integral holds near it", 1e30),
    "rebound_travel": ("m", "Rebound travel: the levelling's integral holds near it", 1e30),
}
assert tuple(_ACTIVE_DESCRIPTIONS) == ACTIVE_PARAMETERS

PORTS: list[Port] = [
    *(
        Port(f"wheel{i}.{name}", "input", unit, f"Wheel {i} {desc}", 0.0)
        for i in range(1, MAX_WHEELS + 1)
        for name, unit, desc in (("hub_vz", "m/s", "hub vertical speed (the body at the wheel), up positive"),
                                 ("vz_unsprung", "m/s", "unsprung mass vertical speed, up positive"),
                                 ("compression", "m", "suspension compression from the ride height, bound positive (active laws)"))
    ),
    *(Port(name, "input", unit, desc, 0.0) for name, (unit, desc) in BODY_INPUTS.items()),
    *(
        Port(f"wheel{i}.damping", "output", "N.s/m", f"Wheel {i} damping command, held over the step",
             variability="discrete", depends_on=(f"wheel{i}.hub_vz", f"wheel{i}.vz_unsprung"))
        for i in range(1, MAX_WHEELS + 1)
    ),
    *(
        Port(f"wheel{i}.actuator_command", "output", "N", f"Wheel {i} actuator force command, up on the body, held over the step"
             " (0 with a passive or semi-active law)", variability="discrete",
             depends_on=(*BODY_INPUTS, f"wheel{i}.hub_vz", f"wheel{i}.vz_unsprung"))
        for i in range(1, MAX_WHEELS + 1)
    ),
    *(
        Port(f"wheel{i}.{name}", "parameter", unit, f"Wheel {i} {desc}", start, variability="fixed")
        for i in range(1, MAX_WHEELS + 1)
        for name, (unit, desc, start) in WHEEL_PARAMETERS.items()
    ),
    *(Port(name, "parameter", unit, desc, start, variability="fixed") for name, (unit, desc, start) in BODY_PARAMETERS.items()),
    Port("n_wheels", "parameter", "1", f"Number of wheels in use (1..{MAX_WHEELS})", 6, variability="fixed", type="Integer"),
    Port("law", "parameter", "1", "Suspension law: " + ", ".join(f"{k} {name}" for k, name in enumerate(LAW_NAMES)), 0,
         variability="fixed", type="Integer"),
    Port("c_min", "parameter", "N.s/m", "Smallest coefficient the damper makes", 0.0, variability="fixed"),
    Port("c_max", "parameter", "N.s/m", "Largest coefficient the damper makes", 0.0, variability="fixed"),
    Port("c_sky", "parameter", "N.s/m", "Skyhook gain: the coefficient of the damper to the sky", 0.0, variability="fixed"),
    Port("c_ground", "parameter", "N.s/m", "Groundhook gain: the coefficient of the damper to the ground", 0.0, variability="fixed"),
    Port("alpha", "parameter", "1", "Hybrid blend: 1 skyhook, 0 groundhook", 0.5, variability="fixed"),
    *(Port(name, "parameter", unit, desc, start, variability="fixed") for name, (unit, desc, start) in _ACTIVE_DESCRIPTIONS.items()),
]
