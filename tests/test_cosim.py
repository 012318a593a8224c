from dataclasses import replace

import numpy as np
import pytest

from orchestrator.cosim import ConfigurationError
from orchestrator.cosim.results import RunResult
from orchestrator.rover.inputs import DriveInputs, Schedule, uniform
from orchestrator.rover.maneuvers import thesis_maneuver
from orchestrator.rover.run import run_cosimulation
from orchestrator.rover.spec import PortMapping, SystemSpec, UnitSpec
from orchestrator.rover.topology import ParameterChange
from orchestrator.rover.vehicle import Rover

from .maneuver_checks import check_accel_coast, check_accel_coast_6_vs_8, check_double_vs_front, check_front_steer, check_motor_loss
from .runs import cosim, reference, relative_error
from .third_party.c_wheel import FMI3_PORT_MAP, PORT_MAP, build_c_wheel, build_fmi3_wheel

MANEUVERS = ("accel_coast", "front_steer", "double_steer", "motor_loss")


@pytest.mark.parametrize("n", [6, pytest.param(8, marks=pytest.mark.slow)])
@pytest.mark.parametrize("name", MANEUVERS)
def test_cosimulation_agrees_with_the_reference(fmu_dir, name, n):
    result = cosim(name, n, fmu_dir)
    ref = reference(name, n)
    for signal in ("chassis.X", "chassis.Y", "chassis.yaw", "chassis.vx"):
        error = relative_error(result, ref, signal)
        if error is None:  # stays at zero: compare absolutely
            assert np.abs(result[signal]).max() < 1e-9, signal
        else:
            assert error < 0.005, f"{signal}: {error:.4%} of its range"


@pytest.mark.parametrize("n", [6, 8])
def test_cosimulation_shows_the_thesis_behaviour(fmu_dir, n):
    check_accel_coast(cosim("accel_coast", n, fmu_dir), n)
    check_front_steer(cosim("front_steer", n, fmu_dir), n)
    check_double_vs_front(cosim("front_steer", n, fmu_dir), cosim("double_steer", n, fmu_dir))
    check_motor_loss(cosim("motor_loss", n, fmu_dir))


def test_cosimulation_6_vs_8_wheels(fmu_dir):
    check_accel_coast_6_vs_8(cosim("accel_coast", 6, fmu_dir), cosim("accel_coast", 8, fmu_dir))


def _front_steer(fmu_dir, n=6, **system):
    rover = Rover.default(n)
    m = thesis_maneuver("front_steer", rover)
    return SystemSpec(rover, initial_speed=m.initial_speed, fmu_dir=fmu_dir, **system), m.inputs


def test_time_grid_and_start_at_static_equilibrium(fmu_dir):
    system, inputs = _front_steer(fmu_dir)
    res = run_cosimulation(system, inputs, stop_time=1.0, step_size=0.005)
    assert np.array_equal(res.time, np.array([k * 0.005 for k in range(201)]))
    # no vertical jolt: heave stays at the static equilibrium, suspension forces at the static share
    assert np.abs(res["chassis.z"]).max() < 1e-6 and np.abs(res["chassis.vz"]).max() < 1e-5
    assert res["wheel1.Fz"][0] == pytest.approx(4000 * 1.62 / 6)
    assert res["wheel1.omega"][0] == pytest.approx(res["chassis.vx"][0] / 0.5)


def test_jacobi_and_hold_options_run_and_stay_close(fmu_dir):
    system, inputs = _front_steer(fmu_dir)
    ref = reference("front_steer", 6)
    for options in ({"algorithm": "jacobi"}, {"predictor": "hold"}):
        res = run_cosimulation(system, inputs, stop_time=30.0, step_size=0.005, **options)
        assert relative_error(res, ref, "chassis.Y") < 0.01, options
        assert relative_error(res, ref, "chassis.yaw") < 0.01, options


def test_recording_subset_interval_and_csv(fmu_dir, tmp_path):
    system, inputs = _front_steer(fmu_dir)
    csv = tmp_path / "run.csv"
    res = run_cosimulation(system, inputs, stop_time=2.0, step_size=0.005, output_interval=0.05, record=["chassis.*", "wheel*.slip"], output_path=csv)
    assert len(res.time) == 41 and res.time[-1] == pytest.approx(2.0)
    assert set(res.names()) == {n for n in res.names() if n.startswith("chassis.") or n.endswith(".slip")}
    assert "wheel6.slip" in res.names() and "wheel1.Fx" not in res.names()
    back = RunResult.from_csv(csv)
    assert np.array_equal(back.time, res.time)
    for name in res.names():
        assert np.array_equal(back[name], res[name]), name


def test_a_parameter_change_event_takes_effect(fmu_dir):
    system, _ = _front_steer(fmu_dir)
    t_min = system.rover.minimum_torque()
    inputs = DriveInputs(uniform(6, Schedule.constant(1.3 * t_min)), uniform(6, Schedule.constant(0.0)))
    events = [ParameterChange(2.0, f"wheel{i}", "soil.friction_angle", np.radians(25.0)) for i in range(1, 7)]
    res = run_cosimulation(system, inputs, stop_time=4.0, step_size=0.005, events=events)
    assert res.at("wheel1.slip", 3.9) > res.at("wheel1.slip", 1.9) + 0.05  # weaker soil, more slip for the same torque
    assert res.at("wheel1.Rb", 3.9) != res.at("wheel1.Rb", 1.9)


def test_a_c_wheel_unit_with_other_names_replaces_a_default_unit(fmu_dir, tmp_path):
    c_fmu = build_c_wheel(tmp_path)
    system, inputs = _front_steer(fmu_dir)
    wheels = list(system.wheels)
    wheels[2] = UnitSpec(fmu=c_fmu, port_map=PORT_MAP)  # steering in degrees and forces in kN: converted by their units
    # the C wheel offers no force law: compared with the default units without it, exactly
    system = replace(system, force_law=False)
    swapped = SystemSpec(system.rover, wheels=tuple(wheels), initial_speed=system.initial_speed, fmu_dir=fmu_dir, force_law=False)
    a = run_cosimulation(system, inputs, stop_time=12.0, step_size=0.005)
    b = run_cosimulation(swapped, inputs, stop_time=12.0, step_size=0.005)
    assert b.metadata["fmus"]["wheel3"]["path"].endswith("CWheel.fmu")
    for name in ("chassis.X", "chassis.Y", "chassis.yaw", "chassis.vx", "wheel3.omega", "wheel3.Fx", "wheel3.Fy", "wheel3.slip", "wheel3.sinkage"):
        assert np.abs(a[name] - b[name]).max() <= 1e-9 * max(np.ptp(a[name]), 1.0), name
    assert "wheel3.traction" in a.names() and "wheel3.traction" not in b.names()  # diagnostics it lacks are not recorded


def test_an_fmi3_wheel_unit_replaces_a_default_unit(fmu_dir, tmp_path):
    pytest.importorskip("pythonfmu3")
    fmu3 = build_fmi3_wheel(tmp_path)
    system, inputs = _front_steer(fmu_dir)
    wheels = list(system.wheels)
    wheels[2] = UnitSpec(fmu=fmu3, port_map=FMI3_PORT_MAP)
    system = replace(system, force_law=False)
    swapped = SystemSpec(system.rover, wheels=tuple(wheels), initial_speed=system.initial_speed, fmu_dir=fmu_dir, force_law=False)
    a = run_cosimulation(system, inputs, stop_time=5.0, step_size=0.005)
    b = run_cosimulation(swapped, inputs, stop_time=5.0, step_size=0.005)
    assert b.metadata["fmus"]["wheel3"]["path"].endswith("Fmi3Wheel.fmu")
    assert "soil.cohesion" in b.metadata["skipped_parameters"]["wheel3"]  # parameters it lacks are listed, not fatal
    for name in ("chassis.X", "chassis.Y", "chassis.yaw", "wheel3.omega", "wheel3.Fx", "wheel3.wheel_load"):
        assert np.abs(a[name] - b[name]).max() <= 1e-12 * max(np.ptp(a[name]), 1.0), name


def test_an_explicit_port_map_scale(fmu_dir, tmp_path):
    # the same C unit, its steering input declared without a unit: the map gives the degrees
    c_fmu = build_c_wheel(tmp_path)
    system, inputs = _front_steer(fmu_dir)
    port_map = dict(PORT_MAP, steer=PortMapping("steerDeg", scale=180.0 / np.pi))
    wheels = list(system.wheels)
    wheels[0] = UnitSpec(fmu=c_fmu, port_map=port_map)
    system = replace(system, force_law=False)
    swapped = SystemSpec(system.rover, wheels=tuple(wheels), initial_speed=system.initial_speed, fmu_dir=fmu_dir, force_law=False)
    a = run_cosimulation(system, inputs, stop_time=3.0, step_size=0.005)
    b = run_cosimulation(swapped, inputs, stop_time=3.0, step_size=0.005)
    assert np.abs(a["chassis.yaw"] - b["chassis.yaw"]).max() < 1e-9


def _problems(system, inputs, tmp_path):
    csv = tmp_path / "never.csv"
    with pytest.raises(ConfigurationError) as info:
        run_cosimulation(system, inputs, stop_time=1.0, output_path=csv)
    assert not csv.exists()  # nothing stepped, nothing written
    return str(info.value)


def test_broken_definitions_fail_before_stepping(fmu_dir, tmp_path):
    system, inputs = _front_steer(fmu_dir)
    c_fmu = build_c_wheel(tmp_path)
    me_only = build_c_wheel(tmp_path, model_identifier="CWheelME", cosimulation=False)

    def with_wheel(index, spec):
        wheels = list(system.wheels)
        wheels[index - 1] = spec
        return SystemSpec(system.rover, wheels=tuple(wheels), initial_speed=system.initial_speed, fmu_dir=fmu_dir)

    msg = _problems(with_wheel(3, UnitSpec(fmu=fmu_dir / "Chassis.fmu")), inputs, tmp_path)
    assert "wheel3 (Chassis.fmu): no variable 'hub_z' for the input port 'hub_z'" in msg
    assert "no variable 'Fx' for the output port 'Fx'" in msg

    msg = _problems(with_wheel(2, UnitSpec(fmu=c_fmu, port_map=dict(PORT_MAP, hub_vx="hubVelocityX"))), inputs, tmp_path)
    assert "wheel2 (CWheel.fmu): no variable 'hubVelocityX' for the input port 'hub_vx' (mapped to 'hubVelocityX')" in msg

    msg = _problems(with_wheel(4, UnitSpec(fmu=me_only, port_map=PORT_MAP)), inputs, tmp_path)
    assert "wheel4:" in msg and "CWheelME.fmu: not a co-simulation FMU (it supports: modelExchange)" in msg

    msg = _problems(with_wheel(1, UnitSpec(parameters={"soil.no_such_thing": 1.0})), inputs, tmp_path)
    assert "wheel1 (WheelSuspension.fmu): no parameter 'soil.no_such_thing'" in msg

    msg = _problems(with_wheel(1, UnitSpec(parameters={"Fx": 1.0})), inputs, tmp_path)
    assert "wheel1 (WheelSuspension.fmu): 'Fx' is an output, not a parameter" in msg

    msg = _problems(with_wheel(5, UnitSpec(fmu=c_fmu, port_map=dict(PORT_MAP, torque="hubVelX"))), inputs, tmp_path)
    assert "wheel5 (CWheel.fmu): 'hubVelX' (mapped to 'hubVelX') has unit 'm/s', incompatible with 'N.m' of port 'torque'" in msg

    msg = _problems(with_wheel(6, UnitSpec(port_map={"hub_speed": "hub_vx"})), inputs, tmp_path)
    assert "wheel6: port map names 'hub_speed', which is not a port of the wheel contract" in msg

    msg = _problems(with_wheel(2, UnitSpec(fmu=tmp_path / "missing.fmu")), inputs, tmp_path)
    assert "wheel2:" in msg and "missing.fmu: no such FMU file" in msg

    msg = _problems(with_wheel(2, UnitSpec(port_map={"Fx": "hub_vx"})), inputs, tmp_path)
    assert "'hub_vx' (mapped to 'hub_vx') is an input, expected an output for port 'Fx'" in msg
