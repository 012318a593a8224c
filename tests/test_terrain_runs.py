"""The terrain unit, grades and the speed hold on real runs of the FMUs (model §7-8):
level ground unchanged bit for bit, steady climbs against the static analysis, the
monolithic reference on a step and a ramp profile, and the terrain scenarios end to end."""

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from orchestrator.apps.cli import main
from orchestrator.apps.runner import run_scenario
from orchestrator.apps.scenario import load_scenario
from orchestrator.cosim.results import RunResult
from orchestrator.rover.maneuvers import thesis_maneuver
from orchestrator.rover.run import run_cosimulation
from orchestrator.rover.spec import SystemSpec
from orchestrator.rover.static import steady_climb
from orchestrator.rover.vehicle import Rover
from orchestrator.tools.compliance import FAIL, check_fmu
from terrain_fmu.surface import Terrain

from .runs import run_named

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def test_level_terrain_unit_changes_nothing(fmu_dir):
    rover = Rover.default(6)
    m = thesis_maneuver("front_steer", rover)
    runs = [run_cosimulation(SystemSpec(rover, terrain=terrain, initial_speed=m.initial_speed, fmu_dir=fmu_dir), m.inputs, stop_time=12.0)
            for terrain in (None, Terrain())]
    without, with_unit = runs
    assert "terrain.grade_pitch" in with_unit.signals
    for name in without.names():
        assert np.array_equal(without[name], with_unit[name]), name


@pytest.mark.parametrize("n", [4, 6, 8])
def test_steady_climb_matches_the_static_analysis(n, fmu_dir, tmp_path):
    outcome, r = run_named("grade_climb", tmp_path, fmu_dir, n_wheels=n, duration=30.0)
    grade = math.radians(8.0)
    rover = load_scenario(SCENARIOS / "grade_climb.toml", n_wheels=n).rover()
    ch = rover.chassis
    last = slice(-20, None)  # the last second

    def mean(name):
        return float(np.mean(r[name][last]))

    fx = sum(mean(f"wheel{i}.Fx") for i in range(1, n + 1))
    loads = [mean(f"wheel{i}.wheel_load") for i in range(1, n + 1)]
    assert fx == pytest.approx(ch.planar_mass * ch.gravity * math.sin(grade), rel=5e-3)
    assert sum(loads) == pytest.approx((ch.sprung_mass + n * ch.unsprung_mass) * ch.gravity * math.cos(grade), rel=5e-3)
    assert loads[-1] > loads[0]
    static = steady_climb(rover, grade)
    assert mean("wheel1.torque") == pytest.approx(static.torque, rel=1e-2)
    assert loads == pytest.approx(list(static.wheel_load), rel=1e-2)
    assert [mean(f"wheel{i}.slip") for i in range(1, n + 1)] == pytest.approx(list(static.slip), rel=1e-2)
    assert outcome.summary["motion"] == "moving"
    assert mean("chassis.vx") == pytest.approx(5.0 / 3.6, rel=1e-3)


def _against_reference(name: str, fmu_dir: Path, tmp_path: Path, limit: float = 0.5) -> dict[str, float]:
    _, ref = run_named(name, tmp_path / "reference", fmu_dir, reference=True)
    _, co = run_named(name, tmp_path / "cosim", fmu_dir)
    errors = {}
    for signal in ("chassis.X", "chassis.vx", "chassis.pitch"):
        expected = ref[signal]
        got = np.interp(ref.time, co.time, co[signal])
        errors[signal] = 100.0 * float(np.max(np.abs(got - expected)) / np.ptp(expected))
    assert max(errors.values()) < limit, errors
    return errors


@pytest.mark.slow
def test_step_obstacle_against_the_reference(fmu_dir, tmp_path):
    _against_reference("step_obstacle", fmu_dir, tmp_path)
    outcome, r = run_named("step_obstacle", tmp_path / "again", fmu_dir)
    loads = np.array([r[f"wheel{i}.wheel_load"] for i in range(1, 7)])
    assert np.all(np.isfinite(loads))
    # the wheels meet the 0.15 m step at up to about 2.2 times their static load (docs/terrain.md)
    assert 1.5 * 1242.0 < loads.max() < 3.0 * 1242.0
    assert r["chassis.X"][-1] > 20.0  # over the step and on


SOIL_MAP = """name = "soil_map"
[vehicle]
wheels = 6
steering = "none"
initial_speed_kmh = 5.0
[run]
duration = 20.0
output_interval = 0.01
[inputs.speed]
times = [0.0]
values_kmh = [5.0]
[[terrain.soil]]
region = [5.0, 100.0, 0.0, 10.0]   # loose regolith left of the path from X = 5 m
cohesion = 50.0
friction_angle_deg = 30.0
k_phi = 400000.0
"""


def test_soil_map_gives_each_wheel_the_soil_under_it(fmu_dir, tmp_path):
    f = tmp_path / "soil_map.toml"
    f.write_text(SOIL_MAP)
    scenario = load_scenario(f)
    runs = {}
    for label, reference in (("cosim", False), ("reference", True)):
        outcome = run_scenario(scenario, tmp_path / label, fmu_dir=fmu_dir, reference=reference, progress=False, figures="none",
                               log=lambda *a: None)
        assert outcome.status == "ok", outcome.reason
        runs[label] = RunResult.from_file(tmp_path / label / "results.csv")
    co, ref = runs["cosim"], runs["reference"]
    assert co["wheel1.sinkage"][0] == pytest.approx(co["wheel2.sinkage"][0])  # both on the default soil at the start
    assert co["wheel1.sinkage"][-1] > 1.5 * co["wheel2.sinkage"][-1]  # the left wheels on the loose soil sink deeper
    assert co["chassis.yaw"][-1] > 0.01  # and drag the rover toward it
    for signal in ("chassis.X", "chassis.Y", "chassis.yaw"):
        span = np.ptp(ref[signal])
        assert np.max(np.abs(np.interp(ref.time, co.time, co[signal]) - ref[signal])) < 5e-3 * span, signal


@pytest.mark.slow
def test_ramp_profile_against_the_reference(fmu_dir, tmp_path):
    _against_reference("ramp_profile", fmu_dir, tmp_path)


def test_beyond_the_soil_limit_the_rover_stalls_and_says_so(fmu_dir, tmp_path):
    scenario = load_scenario(SCENARIOS / "grade_climb.toml")
    data = dataclasses.replace(scenario, duration=15.0)
    steep = Terrain.from_dict({"components": [{"kind": "plane", "grade": math.radians(30.0), "direction": 0.0, "origin": [0.0, 0.0]}]})
    outcome = run_scenario(dataclasses.replace(data, terrain=steep), tmp_path, fmu_dir=fmu_dir, progress=False, figures="none",
                           log=lambda *a: None)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert outcome.status == "ok" and summary["motion"].startswith(("stalled", "sliding back"))
    r = RunResult.from_file(tmp_path / "results.csv")
    assert all(np.all(np.isfinite(r[name])) for name in r.names())


def test_crater_field_runs_through_at_the_default_step(fmu_dir, tmp_path):
    outcome, r = run_named("crater_field", tmp_path, fmu_dir, duration=20.0)
    assert outcome.summary["step_size"] == 0.005
    assert np.ptp(r["terrain.ground_z"]) > 0.05  # it did meet the craters
    assert all(np.all(np.isfinite(r[name])) for name in r.names())


@pytest.mark.slow
@pytest.mark.parametrize("name", ["grade_climb", "cross_slope", "ramp_profile", "step_obstacle", "crater_field"])
def test_terrain_scenarios_run_with_figures(name, fmu_dir, tmp_path):
    scenario = load_scenario(SCENARIOS / f"{name}.toml")
    outcome = run_scenario(scenario, tmp_path, fmu_dir=fmu_dir, progress=False, log=lambda *a: None)
    assert outcome.status == "ok", outcome.reason
    for figure in ("terrain", "elevation", "drive_power", "terrain_z"):
        assert (tmp_path / "figures" / f"{figure}.png").is_file()
    if name == "cross_slope":
        r = outcome.result
        assert r["chassis.Y"][-1] < -1.0 and r["chassis.yaw"][-1] < 0.0  # drifts downhill (to the right) and turns down


def test_terrain_unit_passes_the_compliance_checks(fmu_dir):
    checks = check_fmu(fmu_dir / "Terrain.fmu")
    assert not [c for c in checks if c.status == FAIL], checks
    assert any(c.name == "port contract" and "terrain" in c.reason for c in checks)


def test_static_grade_command(capsys):
    assert main(["static", "--wheels", "6", "--grade", "0", "8", "12", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    climbs = rows[0]["grades"]
    assert climbs[0]["T_grade"] == pytest.approx(238.4, abs=0.05) and climbs[1]["T_grade"] == pytest.approx(322.8, abs=0.05)
    assert climbs[2]["feasible"] is False and climbs[2]["slip"][0] is None
    assert rows[0]["gradeability_deg"] == pytest.approx(11.05, abs=0.01)
    assert main(["static", "--grade", "8"]) == 0
    assert "gradeability at slip <= 1: 11.05 deg" in capsys.readouterr().out
    assert main(["static", "--grade", "45"]) == 2
    assert "--grade" in capsys.readouterr().err


BAD_TERRAIN = [
    ("missing height map", '[[terrain.height_map]]\nfile = "nowhere.npy"\nspacing = 1.0\n', "terrain.height_map[0].file", "no such"),
    ("not a 2-D grid", '[[terrain.height_map]]\nfile = "line.npy"\nspacing = 1.0\n', "terrain.height_map[0].file", "2-D grid"),
    ("NaN heights", '[[terrain.height_map]]\nfile = "nan.csv"\nspacing = 1.0\n', "terrain.height_map[0].file", "NaN"),
    ("zero spacing", '[[terrain.height_map]]\nfile = "ok.npy"\nspacing = 0.0\n', "terrain.height_map[0].spacing", "positive"),
    ("PNG without a scale", '[[terrain.height_map]]\nfile = "ok.png"\nspacing = 1.0\n', "terrain.height_map[0].height_scale", "missing"),
    ("grade of 45 deg", "[terrain.plane]\ngrade_deg = 45.0\n", "terrain.plane[0].grade_deg", "within +-45"),
    ("unknown component", "[[terrain.volcano]]\nx = 1.0\n", "terrain.volcano", "unknown key"),
    ("crater without diameter", "[[terrain.crater]]\nx = 1.0\ny = 2.0\n", "terrain.crater[0].diameter", "missing"),
    ("bad procedural area", "[[terrain.procedural]]\nseed = 1\narea = [0.0, 10.0, 5.0]\n", "terrain.procedural[0].area", "4 numbers"),
    ("speed setting without a speed", "[driver]\ntorque_limit = 300.0\n", "driver.torque_limit", "[inputs.speed]"),
    ("soil value out of range", "[[terrain.soil]]\nregion = [0.0, 1.0, 0.0, 1.0]\ncohesion = -5.0\n", "terrain.soil[0].cohesion", ">= 0"),
    ("soil region without soil", "[[terrain.soil]]\nregion = [0.0, 1.0, 0.0, 1.0]\n", "terrain.soil[0].region", "soil key"),
    ("empty soil region", "[[terrain.soil]]\nregion = [1.0, 1.0, 0.0, 1.0]\ncohesion = 5.0\n", "terrain.soil[0].region", "x_max > x_min"),
]


@pytest.mark.parametrize("label, section, key, expected", BAD_TERRAIN, ids=[b[0] for b in BAD_TERRAIN])
def test_bad_terrain_input(label, section, key, expected, tmp_path, capsys):
    from PIL import Image

    np.save(tmp_path / "line.npy", np.zeros(4))
    np.save(tmp_path / "ok.npy", np.zeros((3, 3)))
    (tmp_path / "nan.csv").write_text("0,0\n0,nan\n")
    Image.fromarray(np.zeros((3, 3), dtype=np.uint16)).save(tmp_path / "ok.png")
    f = tmp_path / "bad.toml"
    f.write_text('[vehicle]\nwheels = 6\n[run]\nduration = 1.0\n' + section)
    assert main(["run", str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(f) in err and key in err and expected in err, err
    assert not (tmp_path / "out").exists()
