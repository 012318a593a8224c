import filecmp
import subprocess
import sys
import textwrap
import zipfile
from xml.etree import ElementTree as ET

import fmpy
import numpy as np
import pytest
from fmpy.validation import validate_fmu

from orchestrator.rover.reference import simulate_wheel_reference
from orchestrator.tools.build import build_fmus
from wheel_fmu.unit import WheelInputs, WheelState, static_operating_point, wheel_unit_defaults

from .fmu_driver import Driven

P6 = wheel_unit_defaults(6)
T_ACCEL = 1.3 * static_operating_point(P6).minimum_torque
V_1KMH = 1 / 3.6


def model_description(path):
    with zipfile.ZipFile(path) as z:
        return ET.fromstring(z.read("modelDescription.xml"))


@pytest.mark.parametrize("name", ["Chassis", "WheelSuspension", "DriverSchedule", "Terrain"])
def test_fmpy_validation_is_clean(fmu_dir, name):
    assert validate_fmu(str(fmu_dir / f"{name}.fmu")) == []


@pytest.mark.parametrize("name", ["Chassis", "WheelSuspension", "DriverSchedule", "Terrain"])
def test_model_description_quality(fmu_dir, name):
    root = model_description(fmu_dir / f"{name}.fmu")
    units = {u.get("name") for u in root.find("UnitDefinitions")}
    variables = root.find("ModelVariables").findall("ScalarVariable")
    for sv in variables:
        typed = sv[0]
        assert sv.get("description"), sv.get("name")
        if typed.tag == "Real" and typed.get("unit") is not None:
            assert typed.get("unit") in units
        if sv.get("causality") == "output":
            assert "start" not in typed.attrib and sv.get("initial") == "calculated"
        else:
            assert "start" in typed.attrib
    dimensionless = {"slip", "spin_tolerance", "shear_damping_ratio", "n_wheels", "schedule", "wong_reece.c1", "wong_reece.c2",
                     "wong_reece.rebound", "traction_control", "slip_target", "traction_control_gain",
                         "actuator_efficiency", "sky_damping_ratio", "damper_relief", "levelling_gain"}
    # soil.n, soil.n1, ground.K_c, wheel3.ground.K_gamma, ..., the driver's wheel<i>.slip and its table's shares, counts and codes
    ratios = (".n", ".n1", ".K_c", ".K_gamma", ".slip", ".hold_share", "_interpolation", "table.points", "table.speed_hold", "table.speed_along_wheels")
    assert all(sv[0].get("unit") for sv in variables
               if sv[0].tag == "Real" and sv.get("name") not in dimensionless and not sv.get("name").endswith(ratios))
    assert root.find("DefaultExperiment") is not None
    outputs = root.find("ModelStructure/Outputs")
    initial = root.find("ModelStructure/InitialUnknowns")
    assert len(outputs) == len(initial) == sum(sv.get("causality") == "output" for sv in variables)


def test_output_dependencies_are_the_true_ones(fmu_dir):
    def deps(root):
        variables = root.find("ModelVariables").findall("ScalarVariable")
        name_of = {str(i): sv.get("name") for i, sv in enumerate(variables, start=1)}
        return {name_of[u.get("index")]: {name_of[d] for d in u.get("dependencies").split()} for u in root.find("ModelStructure/Outputs")}

    wheel = deps(model_description(fmu_dir / "WheelSuspension.fmu"))
    assert wheel["Fx"] == {"hub_vx", "hub_vy", "steer", "terrain_z"}
    assert wheel["Fz"] == {"hub_z", "hub_vz", "damping"} and wheel["vz_unsprung"] == set()
    assert wheel["omega"] == set() and "torque" not in set().union(*wheel.values())
    chassis = deps(model_description(fmu_dir / "Chassis.fmu"))
    assert chassis["wheel1.hub_vx"] == set() and chassis["X"] == set()
    assert "wheel3.Fx" in chassis["ax"] and "wheel3.Fz" not in chassis["ax"]
    assert "wheel3.Fz" in chassis["seat1.az"] and "grade_pitch" in chassis["az"]
    controller = deps(model_description(fmu_dir / "SuspensionController.fmu"))
    assert controller["wheel2.damping"] == {"wheel2.hub_vz", "wheel2.vz_unsprung"}


def test_same_source_gives_the_same_fmu(fmu_dir, tmp_path):
    build_fmus(tmp_path)
    for name in ("Chassis", "WheelSuspension"):
        assert filecmp.cmp(fmu_dir / f"{name}.fmu", tmp_path / f"{name}.fmu", shallow=False)


def test_wheel_standalone_reaches_steady_slip_under_simulate_fmu(fmu_dir):
    signal = np.array([(0.0, V_1KMH, T_ACCEL)], dtype=[("time", float), ("hub_vx", float), ("torque", float)])
    res = fmpy.simulate_fmu(
        str(fmu_dir / "WheelSuspension.fmu"), start_values={"omega0": V_1KMH / 0.5}, input=signal,
        output=["Fx_gross", "slip", "omega"], stop_time=1.0, step_size=0.01,
    )
    assert P6.wheel_radius * res["Fx_gross"][-1] == pytest.approx(T_ACCEL, rel=1e-9)
    assert 0.2 < res["slip"][-1] < 0.5


def test_chassis_standalone_follows_the_closed_form_under_simulate_fmu(fmu_dir):
    # equal thrust on every wheel and the static suspension forces: uniform acceleration
    fx, fz = 115.0, 4000 * 1.62 / 6
    fields = [("time", float)] + [(f"wheel{i}.{c}", float) for i in range(1, 7) for c in ("Fx", "Fz")]
    signal = np.array([(0.0, *([fx, fz] * 6))], dtype=fields)
    res = fmpy.simulate_fmu(
        str(fmu_dir / "Chassis.fmu"), start_values={"vx0": 1.0}, input=signal, output=["vx", "X", "Y", "yaw", "z"], stop_time=2.0, step_size=0.01
    )
    a = 6 * fx / 4600
    assert res["vx"][-1] == pytest.approx(1.0 + a * 2.0, rel=1e-12)
    assert res["X"][-1] == pytest.approx(2.0 + 0.5 * a * 4.0, rel=1e-12)
    assert abs(res["Y"][-1]) < 1e-12 and abs(res["yaw"][-1]) < 1e-12 and abs(res["z"][-1]) < 1e-12


@pytest.mark.parametrize("h", [0.001, 0.005, 0.01, 0.02])
def test_wheel_fmu_agrees_with_the_monolithic_reference(fmu_dir, h):
    unit = Driven(fmu_dir / "WheelSuspension.fmu", parameters={"omega0": V_1KMH / 0.5})
    unit.set(hub_vx=V_1KMH, torque=T_ACCEL)
    times, omega, fx = [0.0], [], []
    omega.append(unit.get("omega")[0])
    fx.append(unit.get("Fx")[0])
    for _ in range(int(round(1.0 / h))):
        unit.step(h)
        times.append(unit.t)
        w, f = unit.get("omega", "Fx")
        omega.append(w)
        fx.append(f)
    unit.close()
    ref = simulate_wheel_reference(P6, WheelInputs(hub_vx=V_1KMH, torque=T_ACCEL), initial_state=WheelState(omega=V_1KMH / 0.5), times=times)
    assert np.all(np.isfinite(omega)) and np.all(np.isfinite(fx))
    assert np.max(np.abs(np.array(omega) - ref["omega"]) / np.abs(ref["omega"])) < 0.005
    assert np.max(np.abs(np.array(fx) - ref["Fx"])) < 0.005 * np.ptp(ref["Fx"])
    assert abs(fx[-1] - ref["Fx"][-1]) < 0.005 * abs(ref["Fx"][-1])


def test_wheel_forces_have_direct_feedthrough(fmu_dir):
    unit = Driven(fmu_dir / "WheelSuspension.fmu", parameters={"omega0": 2.0})
    unit.set(hub_vx=1.0)
    fx_rolling = unit.get("Fx")[0]
    unit.set(hub_vx=1.2)  # no step in between
    assert unit.get("Fx")[0] < fx_rolling
    unit.set(hub_z=0.01)
    assert unit.get("Fz")[0] == pytest.approx(P6.sprung_load - P6.suspension_stiffness * 0.01)
    unit.close()


def _run(unit, n, h=0.01):
    out = []
    for _ in range(n):
        unit.step(h)
        out.append(unit.get(*unit.recorded))
    return out


@pytest.mark.parametrize("name, inputs, recorded", [
    ("WheelSuspension", {"hub_vx": 1.0, "torque": 300.0, "hub_z": 0.003}, ("omega", "Fx", "z_unsprung", "slip")),
    ("Chassis", {"wheel1.Fx": 200.0, "wheel2.Fy": 50.0, "wheel1.Fz": 1200.0}, ("X", "Y", "yaw", "vx", "pitch", "roll", "wheel3.hub_z")),
])
def test_fmu_state_round_trip_is_exact(fmu_dir, name, inputs, recorded):
    unit = Driven(fmu_dir / f"{name}.fmu")
    unit.recorded = recorded
    unit.set(**inputs)
    _run(unit, 7)
    state = unit.fmu.getFMUstate()
    t_saved = unit.t
    first = _run(unit, 20)
    unit.fmu.setFMUstate(state)
    unit.t = t_saved
    assert _run(unit, 20) == first
    blob = unit.fmu.serializeFMUstate(state)
    restored = unit.fmu.deSerializeFMUstate(blob)
    unit.fmu.setFMUstate(restored)
    unit.t = t_saved
    assert _run(unit, 20) == first
    unit.fmu.freeFMUstate(state)
    unit.fmu.freeFMUstate(restored)
    unit.close()


def test_reset_gives_a_fresh_instance(fmu_dir):
    unit = Driven(fmu_dir / "WheelSuspension.fmu", parameters={"omega0": 2.0})
    unit.recorded = ("omega", "Fx")
    unit.set(hub_vx=1.0, torque=250.0)
    first = _run(unit, 30)
    unit.fmu.reset()
    unit.initialize({"omega0": 2.0})
    unit.set(hub_vx=1.0, torque=250.0)
    assert _run(unit, 30) == first
    unit.close()


def test_instances_in_one_process_are_independent(fmu_dir):
    def alone(torque):
        u = Driven(fmu_dir / "WheelSuspension.fmu", name=f"alone{torque}", parameters={"omega0": 2.0})
        u.recorded = ("omega", "Fx")
        u.set(hub_vx=1.0, torque=torque)
        out = _run(u, 25)
        u.close()
        return out

    expected = {tq: alone(tq) for tq in (100.0, 300.0)}
    units = {}
    for tq in (100.0, 300.0, 100.0):
        u = Driven(fmu_dir / "WheelSuspension.fmu", name=f"w{len(units)}", parameters={"omega0": 2.0})
        u.recorded = ("omega", "Fx")
        u.set(hub_vx=1.0, torque=tq)
        units[len(units)] = (tq, u, [])
    chassis = Driven(fmu_dir / "Chassis.fmu", name="chassis")
    for _ in range(25):
        for _tq, u, out in units.values():
            u.step(0.01)
            out.append(u.get(*u.recorded))
        chassis.step(0.01)
    for tq, u, out in units.values():
        assert out == expected[tq]
        u.close()
    chassis.close()


def test_fmus_run_without_the_project_importable(fmu_dir, tmp_path):
    script = textwrap.dedent(f"""
        import sys, importlib.abc
        BLOCKED = ("wheel_fmu", "chassis_fmu", "fmu_common", "orchestrator")
        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path, target=None):
                if name.split(".")[0] in BLOCKED:
                    raise ImportError("blocked: " + name)
        sys.meta_path.insert(0, Block())
        import fmpy, numpy as np
        sig = np.array([(0.0, 1.0, 200.0)], dtype=[("time", float), ("hub_vx", float), ("torque", float)])
        wheel = r"{fmu_dir / 'WheelSuspension.fmu'}"
        r = fmpy.simulate_fmu(wheel, start_values={{"omega0": 2.0}}, input=sig, output=["Fx_gross"], stop_time=0.5, step_size=0.01)
        assert abs(0.5 * r["Fx_gross"][-1] - 200.0) < 1e-6, r["Fx_gross"][-1]
        r = fmpy.simulate_fmu(r"{fmu_dir / 'Chassis.fmu'}", start_values={{"vx0": 1.0}}, output=["X"], stop_time=0.5, step_size=0.01)
        assert r["X"][-1] > 0.4
        loaded = sorted(m for m in sys.modules if m.split(".")[0] in BLOCKED)
        assert not loaded, loaded
        private = [m for m in sys.modules if m.startswith(("rover_wheel_", "rover_chassis_"))]
        assert any(m.endswith(".wheel_fmu.unit") for m in private) and any(m.endswith(".chassis_fmu.dynamics") for m in private)
        print("ok")
    """)
    done = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stdout.strip().endswith("ok"), done.stdout + done.stderr


@pytest.mark.parametrize("name", ["Chassis", "WheelSuspension", "DriverSchedule", "Terrain", "SuspensionController"])
def test_initial_unknowns_list_their_true_dependencies(name, fmu_dir):
    """At initialization an output depends on the inputs it depends on while stepping and on the
    parameters, never on every input (a host would suspect algebraic loops through them)."""
    root = model_description(fmu_dir / f"{name}.fmu")
    variables = root.find("ModelVariables").findall("ScalarVariable")
    parameters = {str(i) for i, sv in enumerate(variables, start=1) if sv.get("causality") == "parameter"}
    stepping = {u.get("index"): set(u.get("dependencies").split()) for u in root.find("ModelStructure/Outputs")}
    initial = {u.get("index"): set(u.get("dependencies").split()) for u in root.find("ModelStructure/InitialUnknowns")}
    assert initial.keys() == stepping.keys()
    for index, deps in initial.items():
        assert deps == stepping[index] | parameters


def test_without_a_compiler_the_fmu_keeps_pythonfmus_binary_and_says_so(fmu_dir, monkeypatch, capsys):
    """No C compiler at build time: no type guard (the Python units' own check remains), one line saying so."""
    from orchestrator.tools import build

    with zipfile.ZipFile(fmu_dir / "Chassis.fmu") as z:
        entries = {name: z.read(name) for name in z.namelist()}
    pythonfmu_binary = entries.pop("binaries/linux64/Chassis_pythonfmu.so")
    entries["binaries/linux64/Chassis.so"] = pythonfmu_binary
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(build.shutil, "which", lambda name: None)
    build._guard(entries, "Chassis")
    assert entries["binaries/linux64/Chassis.so"] == pythonfmu_binary and "binaries/linux64/Chassis_pythonfmu.so" not in entries
    assert "Chassis: no type guard (needs Linux and a C compiler)" in capsys.readouterr().err
    monkeypatch.setenv("CC", "false")  # a compiler that fails: the build stops, saying why
    with pytest.raises(RuntimeError, match="compiling fmi2_guard.c failed"):
        build._guard(entries, "Chassis")
