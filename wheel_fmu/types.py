"""The wheel-suspension unit's quantities: parameters, state, inputs and outputs, and the parameters' defaults (model §2, §3).

States, measured from static equilibrium: ``z_unsprung`` [m] and
``vz_unsprung`` [m/s] of the unsprung mass (up positive) and the wheel spin
``omega`` [rad/s]; with the transient slip model (model §11) also the shear
displacements ``shear_x``, ``shear_y`` [m] and the resistances' direction.
Inputs come from the chassis (hub position and velocity in the body frame),
the driver (``steer`` [rad], ``torque`` [N m]) and the ground (``terrain_z``
[m], ``ground_gravity`` [m/s^2]). Standard library only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import NamedTuple

from .soil import (
    Soil,
    sinkage,
)
from .suspension import Actuator, ForceTable, Stops
from .wong_reece import WongReece

SOIL_MODELS = ("thesis", "wong_reece")
DEFAULT_TRAVEL = 0.3  # [m] each way from the ride height: no shipped scenario reaches it (model §14)
DEFAULT_STOP_STIFFNESS = 1e7  # [N/m^2]: 4 kN, about four static wheel loads, 2 cm into a stop
SLIP_SINKAGES = ("none", "ding")


@dataclass(frozen=True)
class WheelUnitParams:
    """Every parameter of one wheel-suspension unit (SI units).

    ``sprung_load`` is this wheel's static share of the sprung weight, m_s g / N.
    ``max_substep`` caps the internal integration step [s] (0: no cap);
    ``spin_tolerance`` is the relative local error allowed on the wheel spin.
    ``transient_slip`` selects the transient slip model of model §11 (shear
    displacements as states, :mod:`wheel_fmu.transient`) over the steady one of
    §3; ``shear_damping_ratio`` is that model's damping of the shear rates.
    ``soil_model`` "wong_reece" replaces §3's longitudinal soil forces by model §10's
    (:mod:`wheel_fmu.wong_reece`, parameters ``wong_reece``): slip sinkage, F_x,net = DP,
    J w' = T - T_s; the lateral force keeps §3's form on that contact. Steady slip only.
    ``slip_sinkage`` "ding" lets either soil model's sinkage exponent grow with slip,
    n + n1 max(s, 0) (model §12, the soil's ``n1``); ``grouser_height`` [m] and
    ``grouser_count`` give the rim's grousers, which shear the soil at their tips (model §12).
    Both with the steady slip model. ``spin_locked``: the wheel is held still (a seized motor
    or gear, model §13): its spin stays 0 whatever the torque, and the ground skids it.
    The suspension's elements (model §14, :mod:`.suspension`): ``spring_table`` and ``damper_table``
    ((compression [m], force [N]) and (compression rate [m/s], force [N]) pairs; empty: the linear
    k_s, c_s), the stops at ``bump_travel`` and ``rebound_travel`` [m] from the ride height with
    ``stop_stiffness`` [N/m^2]; an active actuator where ``actuator_force_max`` [N] > 0, with its lag
    ``actuator_lag`` [s], ``actuator_efficiency`` and ``actuator_idle_power`` [W].
    """

    unsprung_mass: float = 100.0
    wheel_radius: float = 0.5
    wheel_width: float = 0.4
    spin_inertia: float = 7.5
    suspension_stiffness: float = 37899.0
    suspension_damping: float = 5027.0
    radial_stiffness: float = 58690.0
    sprung_load: float = 1080.0
    gravity: float = 1.62
    v_eps: float = 0.01
    max_substep: float = 0.0
    spin_tolerance: float = 1e-4
    shear_damping_ratio: float = 0.5
    transient_slip: bool = False
    soil: Soil = field(default_factory=Soil)
    soil_model: str = "thesis"
    wong_reece: WongReece = field(default_factory=WongReece)
    slip_sinkage: str = "none"
    grouser_height: float = 0.0
    grouser_count: int = 0
    spin_locked: bool = False
    spring_table: tuple[tuple[float, float], ...] = ()
    damper_table: tuple[tuple[float, float], ...] = ()
    bump_travel: float = DEFAULT_TRAVEL
    rebound_travel: float = DEFAULT_TRAVEL
    stop_stiffness: float = DEFAULT_STOP_STIFFNESS
    actuator_force_max: float = 0.0
    actuator_lag: float = 0.02
    actuator_efficiency: float = 0.7
    actuator_idle_power: float = 20.0

    def __post_init__(self) -> None:
        if self.soil_model not in SOIL_MODELS:
            raise ValueError(f"soil_model must be one of {', '.join(SOIL_MODELS)}, got {self.soil_model!r}")
        if self.soil_model == "wong_reece" and self.transient_slip:
            raise ValueError("the Wong-Reece soil model runs with the steady slip model only (the transient one relaxes §3's shear)")
        if self.slip_sinkage not in SLIP_SINKAGES:
            raise ValueError(f"slip_sinkage must be one of {', '.join(SLIP_SINKAGES)}, got {self.slip_sinkage!r}")
        if not (self.grouser_height >= 0.0 and self.grouser_count >= 0) or (self.grouser_height > 0.0) != (self.grouser_count > 0):
            raise ValueError(f"grousers need both a height > 0 and a count > 0 (or neither), got height {self.grouser_height} m "
                             f"and count {self.grouser_count}")
        if self.transient_slip and (self.slip_sinkage != "none" or self.grouser_height > 0.0):
            raise ValueError("slip sinkage and grousers (model §12) run with the steady slip model only")
        for name in ("spring_table", "damper_table"):
            try:
                getattr(self, name.replace("_table", ""))
            except ValueError as exc:
                raise ValueError(f"{name}: {exc}") from None
        self.stops  # noqa: B018 (checks the travel and the stiffness)
        self.actuator  # noqa: B018

    @cached_property
    def spring(self) -> ForceTable | None:
        """The spring's table (None: linear, k_s)."""
        return ForceTable.of(self.spring_table) if self.spring_table else None

    @cached_property
    def damper(self) -> ForceTable | None:
        """The damper's table (None: linear, c_s)."""
        return ForceTable.of(self.damper_table) if self.damper_table else None

    @cached_property
    def stops(self) -> Stops:
        return Stops(self.bump_travel, self.rebound_travel, self.stop_stiffness)

    @cached_property
    def actuator(self) -> Actuator:
        return Actuator(self.actuator_force_max, self.actuator_lag, self.actuator_efficiency, self.actuator_idle_power)

    @cached_property
    def linear_suspension(self) -> bool:
        """Spring and damper both linear (the stops aside): the unsprung mass moves exactly as a linear oscillator
        within the travel."""
        return not self.spring_table and not self.damper_table

    @property
    def contact_soil(self) -> Soil:
        """The soil the contact is computed on: without slip sinkage its n1 plays no part."""
        if self.slip_sinkage == "none" and self.soil.n1 != 0.0:
            return replace(self.soil, n1=0.0)
        return self.soil

    @property
    def traction_lever(self) -> float:
        """The arm [m] of the gross traction F_x,gross about the axle: §3's traction acts at the grouser
        tips, r + h; Wong–Reece's F_x,gross is T_s / r by definition, its arm r."""
        return self.wheel_radius + self.grouser_height if self.soil_model == "thesis" else self.wheel_radius

    @property
    def static_wheel_load(self) -> float:
        """W_0 = m_s g / N + m_u g [N] (Eq. 2.43 at rest)."""
        return self.sprung_load + self.unsprung_mass * self.gravity


def has_suspension_elements(p: WheelUnitParams) -> bool:
    """Whether the unit's suspension differs from the linear one with the default stops and no actuator (model §14)."""
    return (not p.linear_suspension or p.actuator.fitted
            or (p.bump_travel, p.rebound_travel, p.stop_stiffness) != (DEFAULT_TRAVEL, DEFAULT_TRAVEL, DEFAULT_STOP_STIFFNESS))


class WheelState(NamedTuple):
    z_unsprung: float = 0.0
    vz_unsprung: float = 0.0
    omega: float = 0.0
    shear_x: float = 0.0  # transient slip only: shear displacements j_x, j_y [m]
    shear_y: float = 0.0
    resistance_direction: float = 0.0  # transient slip only: sigma of the resistances [-]
    actuator_force: float = 0.0  # active suspension only: the actuator's force u [N] (model §14)
    actuator_energy: float = 0.0  # and the energy it has drawn [J]


_STEADY_FIELDS = WheelState._fields[:3]
_TRANSIENT_FIELDS = WheelState._fields[3:6]
_ACTUATOR_FIELDS = WheelState._fields[6:]


def state_fields(p: WheelUnitParams) -> tuple[str, ...]:
    """The :class:`WheelState` fields the unit integrates, in the order of :func:`~.forces.derivative`'s rates."""
    return (*_STEADY_FIELDS, *(_TRANSIENT_FIELDS if p.transient_slip else ()), *(_ACTUATOR_FIELDS if p.actuator.fitted else ()))


def state_size(p: WheelUnitParams) -> int:
    """How many of :class:`WheelState`'s fields the unit integrates."""
    return len(state_fields(p))


def packed_state(p: WheelUnitParams, x: WheelState) -> list[float]:
    """The integrated fields of ``x`` (:func:`state_fields`), as a vector."""
    return [getattr(x, name) for name in state_fields(p)]


def unpacked_state(p: WheelUnitParams, values: list[float]) -> WheelState:
    """The state of a vector of :func:`state_fields`."""
    return WheelState(**dict(zip(state_fields(p), values)))


def initial_state(p: WheelUnitParams, omega0: float) -> WheelState:
    """Static equilibrium, spinning at ``omega0`` [rad/s] without slip (the resistances
    of the transient model already opposing that rolling)."""
    if not p.transient_slip:
        return WheelState(0.0, 0.0, omega0)
    return WheelState(0.0, 0.0, omega0, 0.0, 0.0, (omega0 > 0.0) - (omega0 < 0.0))


class WheelInputs(NamedTuple):
    hub_z: float = 0.0
    hub_vz: float = 0.0
    hub_vx: float = 0.0
    hub_vy: float = 0.0
    steer: float = 0.0
    torque: float = 0.0
    terrain_z: float = 0.0
    ground_gravity: float | None = None  # g_z [m/s^2] on a grade (model §7); None: level ground, the parameter gravity
    damping: float | None = None  # [N s/m] commanded by a semi-active controller (model §9); None: the parameter c_s
    actuator_command: float = 0.0  # [N] the force an active controller commands (model §14)


def normal_gravity(p: WheelUnitParams, u: WheelInputs) -> float:
    """g_z, the gravity normal to the ground the wheel stands on [m/s^2]."""
    return p.gravity if u.ground_gravity is None else u.ground_gravity


def suspension_damping(p: WheelUnitParams, u: WheelInputs) -> float:
    """The damper's coefficient [N s/m]: a controller's command (clipped at 0) while one is connected, else c_s."""
    return p.suspension_damping if u.damping is None else max(u.damping, 0.0)


class WheelOutputs(NamedTuple):
    """The unit's outputs; names are the FMI port names of model §5."""

    Fx: float  # body-frame longitudinal force on the chassis [N]
    Fy: float  # body-frame lateral force on the chassis [N]
    Fz: float  # suspension force on the chassis, up positive [N]
    wheel_load: float  # W [N]
    sinkage: float  # z [m]
    slip: float  # s [-]
    slip_angle: float  # alpha [rad]
    omega: float  # [rad/s]
    traction: float  # H [N]
    Fx_gross: float  # [N]
    Fy_gross: float  # [N]
    Fx_wheel: float  # net, wheel frame [N]
    Fy_wheel: float  # net, wheel frame [N]
    Rc: float  # [N]
    Rb: float  # [N]
    drawbar_pull: float  # H - Rc - Rb [N]
    z_unsprung: float  # [m]
    contact_length: float  # [m]
    vz_unsprung: float  # [m/s]
    compression: float  # z_u - hub_z, bound positive [m] (model §14)
    stop_force: float  # the stops' part of Fz [N]
    actuator_force: float  # the actuator's part of Fz [N]
    actuator_power: float  # the power it draws [W]
    actuator_energy: float  # the energy it has drawn [J]


OUTPUT_NAMES: tuple[str, ...] = WheelOutputs._fields
# model §14's, recorded where a unit's elements are set
ELEMENT_OUTPUTS: tuple[str, ...] = ("compression", "stop_force", "actuator_force", "actuator_power", "actuator_energy")
INPUT_NAMES: tuple[str, ...] = WheelInputs._fields
FORCE_INPUTS: tuple[str, ...] = ("hub_vx", "hub_vy", "steer", "terrain_z")  # the inputs Fx and Fy depend on, besides the state


def linearised_soil_stiffness(wheel_load: float, wheel_sinkage: float, soil: Soil) -> float:
    """dW/dz of Eq. 3.2 at a load: ((2n+1)/2) W/z [N/m] (model §2 default of k_t)."""
    return (2.0 * soil.n + 1.0) / 2.0 * wheel_load / wheel_sinkage


def wheel_unit_defaults(
    n_wheels: int,
    *,
    sprung_mass: float = 4000.0,
    unsprung_mass: float = 100.0,
    gravity: float = 1.62,
    natural_frequency: float = 1.2,
    damping_ratio: float = 0.5,
    wheel_radius: float = 0.5,
    wheel_width: float = 0.4,
    soil: Soil | None = None,
    **overrides: float,
) -> WheelUnitParams:
    """Parameters of one unit of an ``n_wheels`` rover (model §2, Eq. 5.4-5.5).

    The suspension is tuned per configuration on the sprung mass share
    m_sw = m_s/N; k_t defaults to the linearised soil stiffness at the static
    load. ``overrides`` replaces any field after the derivation.
    """
    if n_wheels < 2:
        raise ValueError(f"n_wheels must be at least 2, got {n_wheels}")
    soil = soil or Soil()
    m_sw = sprung_mass / n_wheels
    k_s = (2.0 * math.pi * natural_frequency) ** 2 * m_sw
    c_s = 2.0 * damping_ratio * math.sqrt(k_s * m_sw)
    sprung_load = m_sw * gravity
    w0 = sprung_load + unsprung_mass * gravity
    z0 = sinkage(w0, wheel_width, 2.0 * wheel_radius, soil)
    values = dict(
        unsprung_mass=unsprung_mass,
        wheel_radius=wheel_radius,
        wheel_width=wheel_width,
        spin_inertia=0.3 * unsprung_mass * wheel_radius**2,
        suspension_stiffness=k_s,
        suspension_damping=c_s,
        radial_stiffness=linearised_soil_stiffness(w0, z0, soil),
        sprung_load=sprung_load,
        gravity=gravity,
        soil=soil,
    )
    values.update(overrides)
    return WheelUnitParams(**values)
