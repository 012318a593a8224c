"""The malformed-input corpus: every bad scenario or FMU file gets one clear line and exit code 2."""

import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import pytest

from orchestrator.apps.cli import main
from orchestrator.fmi import FmuError, FmuFile

from .runs import SCENARIO_DIR
from .third_party.c_wheel import build_c_wheel, model_description

BASE = (SCENARIO_DIR / "front_steer.toml").read_text()


def edit(old: str, new: str) -> str:
    assert old in BASE, old
    return BASE.replace(old, new, 1)


SCENARIO_CASES = [
    ("unknown top-level key", BASE + '\ncolour = "red"\n', "colour: unknown key"),
    ("unknown vehicle key", edit("drive = ", "wheel_count = 6\ndrive = "), "vehicle.wheel_count: unknown key"),
    ("wheel count of the wrong type", edit("wheels = 6", 'wheels = "six"'), "vehicle.wheels: expected an integer, got str 'six'"),
    ("odd wheel count", edit("wheels = 6", "wheels = 5"), "vehicle.wheels: expected an even wheel count >= 4, got 5"),
    ("too few wheels", edit("wheels = 6", "wheels = 2"), "vehicle.wheels: expected an even wheel count >= 4, got 2"),
    ("negative step", edit("step = 0.005", "step = -0.005"), "run.step: expected a positive number, got -0.005"),
    ("zero step", edit("step = 0.005", "step = 0"), "run.step: expected a positive number, got 0.0"),
    ("NaN step", edit("step = 0.005", "step = nan"), "run.step: expected a finite number, got nan"),
    ("missing duration", edit("duration = 30.0\n", ""), "run.duration: missing; expected a number"),
    ("end before start", edit("duration = 30.0", "duration = -5.0"), "run.duration: expected a positive number, got -5.0"),
    ("step longer than the run", edit("duration = 30.0", "duration = 0.001"), "run.step: expected a step no longer than the duration"),
    ("infinite mass", BASE + "\n[chassis]\nsprung_mass = inf\n", "chassis.sprung_mass: expected a finite number, got inf"),
    ("negative mass", BASE + "\n[chassis]\nsprung_mass = -4000.0\n", "chassis.sprung_mass: expected a positive number, got -4000.0"),
    ("zero unsprung mass", BASE + "\n[chassis]\nunsprung_mass = 0\n", "chassis.unsprung_mass: expected a positive number, got 0.0"),
    ("steering beyond 90 deg", edit("values_deg = [0.0, 5.0, 0.0, -5.0]", "values_deg = [0.0, 95.0, 0.0, -5.0]"),
     "inputs.steer.values_deg[1]: expected a steering angle within +-90 deg, got 95.0"),
    ("times out of order", edit("times = [0.0, 1.0, 10.0, 20.0]", "times = [0.0, 10.0, 1.0, 20.0]"),
     "inputs.steer.times[2]: expected times in increasing order, got 1.0 after 10.0"),
    ("values and times of different lengths", edit("values_deg = [0.0, 5.0, 0.0, -5.0]", "values_deg = [0.0, 5.0]"),
     "inputs.steer.values_deg: expected as many values as times (4), got 2"),
    ("unknown drive", edit('drive = "AWD"', 'drive = "4WD"'), "vehicle.drive: expected one of AWD, FWD, RWD, got '4WD'"),
    ("unknown soil key", BASE + "\n[soil]\nfriction = 0.6\n", "soil.friction: unknown key"),
    ("friction angle out of range", BASE + "\n[soil]\nfriction_angle_deg = 95.0\n", "soil.friction_angle_deg: expected an angle in (0, 90) deg"),
    ("negative cohesion", BASE + "\n[soil]\ncohesion = -1.0\n", "soil.cohesion: expected a number >= 0, got -1.0"),
    ("not TOML", BASE + "\n[run\n", "not valid TOML"),
    ("unknown motor position", BASE + '\n[[events]]\ntime = 1.0\nmotor_failure = "rear-centre"\n',
     "events[0].motor_failure: expected a wheel number 1..6 or one of front-left"),
    ("event after the end", BASE + '\n[[events]]\ntime = 40.0\nmotor_failure = "rear-left"\n', "events[0].time: expected a number <= 30, got 40.0"),
    ("event of no kind", BASE + "\n[[events]]\ntime = 1.0\n", "events[0].motor_failure: missing; an event needs motor_failure"),
    ("a wheel the rover lacks", BASE + "\n[wheel.9]\nradial_stiffness = 6e4\n", "wheel.9: expected a wheel number 1..6, got 9"),
    ("bad torque unit", edit('unit = "T_min"', 'unit = "kNm"'), "inputs.torque.unit: expected one of T_min, N.m, got 'kNm'"),
    ("both speed forms", edit("initial_speed_kmh = 10.0", "initial_speed_kmh = 10.0\ninitial_speed = 2.7"),
     "vehicle.initial_speed_kmh: give either initial_speed [m/s] or initial_speed_kmh, not both"),
    ("steering input without steering", edit('steering = "front"', 'steering = "none"'),
     "inputs.steer.values_deg: the vehicle has steering = 'none', which does not steer: the steering input must stay 0"),
    ("missing FMU", BASE + '\n[units.wheel3]\nfmu = "nope.fmu"\n', "units.wheel3.fmu: expected an FMU file"),
    ("a unit the rover lacks", BASE + '\n[units.wheel9]\nfmu = "default"\n', "units.wheel9: expected 'chassis', 'terrain', 'suspension', 'battery', wheel1..wheel6 or motor1..motor6"),
    ("a port map entry of the wrong type", BASE + "\n[units.wheel2.port_map]\nhub_vx = 3\n",
     "units.wheel2.port_map.hub_vx: expected a variable name or a table { variable, scale, offset }, got 3"),
    ("a zero port scale", BASE + '\n[units.wheel2.port_map]\nsteer = { variable = "steer", scale = 0.0 }\n',
     "units.wheel2.port_map.steer.scale: expected a non-zero number"),
]


@pytest.mark.parametrize("name, text, expected", SCENARIO_CASES, ids=[c[0] for c in SCENARIO_CASES])
def test_malformed_scenario(tmp_path, capsys, name, text, expected):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    assert main(["run", str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert err.startswith(f"rover-cosim run: {f}: ") and expected in err, err
    assert "Traceback" not in err


def test_missing_scenario_file(tmp_path, capsys):
    assert main(["run", str(tmp_path / "nope.toml")]) == 2
    assert f"{tmp_path / 'nope.toml'}: no such scenario file" in capsys.readouterr().err


def test_a_foreign_fmu_lacking_ports_fails_pre_flight(fmu_dir, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    f = tmp_path / "bad.toml"
    f.write_text(BASE + f'\n[units.wheel2]\nfmu = "{fmu_dir / "Chassis.fmu"}"\n')
    assert main(["run", str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "wheel2 (Chassis.fmu): no variable 'hub_z' for the input port 'hub_z'" in err
    assert not (tmp_path / "out" / "results.csv").exists()


@pytest.mark.parametrize("unit, parameter, expected", [
    ("2", "soil.friction_angel", "event at 15 s: wheel2 (WheelSuspension.fmu) has no parameter 'soil.friction_angel'"),
    ('"chassis"', "n_wheels", "event at 15 s: chassis parameter 'n_wheels' is fixed, not tunable"),
])
def test_a_bad_parameter_event_fails_before_the_first_step(fmu_dir, tmp_path, capsys, monkeypatch, unit, parameter, expected):
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    f = tmp_path / "bad.toml"
    f.write_text(BASE + f'\n[[events]]\ntime = 15.0\nunit = {unit}\nparameter = "{parameter}"\nvalue = 6\n')
    assert main(["run", str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and expected in err, err
    assert not (tmp_path / "out" / "results.csv").exists()  # found before anything ran


def test_no_traceback_from_the_command_line(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text(edit("wheels = 6", "wheels = 7"))
    done = subprocess.run([sys.executable, "-m", "orchestrator.apps.cli", "run", str(f)], capture_output=True, text=True, timeout=120,
                          cwd=Path(__file__).resolve().parent.parent)
    assert done.returncode == 2
    assert done.stderr.strip() == f"rover-cosim run: {f}: vehicle.wheels: expected an even wheel count >= 4, got 7"


# --- FMU files --------------------------------------------------------------

def _zip(path: Path, entries: dict[str, bytes | str]) -> Path:
    with zipfile.ZipFile(path, "w") as z:
        for name, data in entries.items():
            z.writestr(name, data)
    return path


@pytest.fixture(scope="module")
def c_fmu(tmp_path_factory) -> Path:
    return build_c_wheel(tmp_path_factory.mktemp("cwheel"))


def _library(c_fmu: Path) -> bytes:
    with zipfile.ZipFile(c_fmu) as z:
        return z.read("binaries/linux64/CWheel.so")


FMU_CASES = [
    ("missing", lambda d, c: d / "absent.fmu", "no such FMU file"),
    ("not a zip", lambda d, c: (d / "text.fmu").write_text("hello") and d / "text.fmu", "not an FMU (not a zip archive)"),
    ("escaping entry", lambda d, c: _zip(d / "evil.fmu", {"modelDescription.xml": model_description(), "../evil.txt": "x"}),
     "archive entry '../evil.txt' would be written outside the extraction folder"),
    ("absolute entry", lambda d, c: _zip(d / "abs.fmu", {"modelDescription.xml": model_description(), "/tmp/rover_evil.txt": "x"}),
     "archive entry '/tmp/rover_evil.txt' would be written outside the extraction folder"),
    ("no model description", lambda d, c: _zip(d / "nomd.fmu", {"binaries/linux64/CWheel.so": _library(c)}), "no modelDescription.xml in the archive"),
    ("malformed XML", lambda d, c: _zip(d / "xml.fmu", {"modelDescription.xml": "<fmiModelDescription fmiVersion='2.0'"}), "malformed modelDescription.xml"),
    ("model exchange only", lambda d, c: _zip(d / "me.fmu", {"modelDescription.xml": model_description(cosimulation=False),
                                                          "binaries/linux64/CWheel.so": _library(c)}),
     "not a co-simulation FMU (it supports: modelExchange)"),
    ("FMI 1.0", lambda d, c: _zip(d / "fmi1.fmu", {"modelDescription.xml": model_description().replace('fmiVersion="2.0"', 'fmiVersion="1.0"')}),
     "FMI version 1.0 is not supported"),
    ("no binary for this platform", lambda d, c: _zip(d / "nobin.fmu", {"modelDescription.xml": model_description(),
                                                                       "binaries/win64/CWheel.dll": b"MZ"}),
     "no binary for this platform (expected binaries/linux64/CWheel.so)"),
]


@pytest.mark.parametrize("name, make, expected", FMU_CASES, ids=[c[0] for c in FMU_CASES])
def test_malformed_fmu_file(tmp_path, c_fmu, name, make, expected):
    path = make(tmp_path, c_fmu)
    before = {p.name for p in Path(tempfile.gettempdir()).glob("rover_fmu_*")}
    with pytest.raises(FmuError) as info:
        FmuFile(path)
    assert str(info.value) == f"{path}: {expected}" or str(info.value).startswith(f"{path}: {expected}")
    after = {p.name for p in Path(tempfile.gettempdir()).glob("rover_fmu_*")}
    assert after <= before  # the extraction folder is gone
    assert not (tmp_path.parent / "evil.txt").exists() and not Path("/tmp/rover_evil.txt").exists()


def test_a_broken_fmu_in_a_scenario_is_one_line(tmp_path, c_fmu, capsys, fmu_dir, monkeypatch):
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    bad = tmp_path / "broken.fmu"
    shutil.copy(c_fmu, bad)
    with zipfile.ZipFile(bad, "a") as z:
        z.writestr("../../escape.txt", "x")
    f = tmp_path / "s.toml"
    f.write_text(BASE + f'\n[units.wheel1]\nfmu = "{bad}"\n')
    assert main(["run", str(f), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "wheel1:" in err and "would be written outside the extraction folder" in err


# --- command-line options -------------------------------------------------

@pytest.mark.parametrize("options, expected", [
    (["--step", "-1"], "--step: expected a positive number, got -1"),
    (["--tolerance", "nan"], "--tolerance: expected a positive number, got nan"),
    (["--checkpoint-every", "0"], "--checkpoint-every: expected a positive number, got 0"),
    (["--wheels", "5"], "--wheels: expected an even wheel count >= 4, got 5"),
])
def test_bad_options_are_one_line_before_anything_starts(tmp_path, capsys, options, expected):
    out = tmp_path / "out"
    assert main(["run", str(SCENARIO_DIR / "front_steer.toml"), "--out", str(out), "--quiet", *options]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and expected in err, err
    assert not out.exists()


def test_host_run_of_a_missing_command_is_one_line(capsys):
    assert main(["host-run", "--", "no-such-command-here"]) == 127
    assert capsys.readouterr().err == "rover-cosim host-run: no-such-command-here: No such file or directory\n"


def test_build_fmus_3_without_pythonfmu3_names_the_extra(tmp_path, monkeypatch, capsys):
    import importlib.util

    from orchestrator.tools import build

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "pythonfmu3" else real(name, *a))
    assert build.main(["--fmi-version", "3", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "rover-cosim[fmi3]" in err
    assert not list(tmp_path.iterdir())


def test_the_compliance_checker_is_skipped_for_fmi3(tmp_path, monkeypatch):
    from orchestrator.tools import compliance

    fake = tmp_path / "fmuCheck"
    fake.write_text("#!/bin/sh\necho 'should not run' >&2\nexit 1\n")
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{tmp_path}:{__import__('os').environ['PATH']}")
    check = compliance._fmucheck(tmp_path / "any.fmu", "3.0")
    assert check.status == compliance.SKIP and "reads FMI 1.0 and 2.0 only" in check.reason
    assert compliance._fmucheck(tmp_path / "any.fmu", "2.0").status == compliance.FAIL  # a 2.0 FMU still goes to the checker
