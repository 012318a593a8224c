"""Design studies on a 2-worker local Dask cluster."""

import re
from pathlib import Path

import pytest

from orchestrator.apps.cli import main
from orchestrator.apps.runner import run_scenario
from orchestrator.apps.scenario import ScenarioError, load_scenario, scenario_from_data
from orchestrator.apps.study import KEY_FIGURES, case_data, load_study, plot_study, run_study

from .runs import SCENARIO_DIR

STUDIES = SCENARIO_DIR / "studies"


def _small(tmp_path: Path, keep_runs: bool = True) -> Path:
    f = tmp_path / "small.toml"
    f.write_text(f"""
name = "small"
base = "{SCENARIO_DIR / 'front_steer.toml'}"
keep_runs = {str(keep_runs).lower()}
[grid]
"vehicle.wheels" = [4, 6]
"run.duration" = [1.0]
"units.wheel2.parameters.sprung_load" = [1080.0, 1e308]   # the second value makes a case fail
""")
    return f


@pytest.fixture(scope="module")
def small_run(tmp_path_factory, fmu_dir):
    tmp = tmp_path_factory.mktemp("study")
    study = load_study(_small(tmp))
    rows = run_study(study, tmp / "out", workers=2, fmu_dir=fmu_dir, progress=False, log=lambda *_: None)
    return study, rows, tmp


def test_a_small_study_with_a_failing_case(small_run):
    study, rows, tmp = small_run
    assert len(rows) == 4
    ok = [r for r in rows if r["status"] == "ok"]
    failed = [r for r in rows if r["status"] == "failed"]
    assert len(ok) == 2 and len(failed) == 2
    assert all(re.match(r"wheel2: (Fz|law\.\w+) = nan", r["error"]) for r in failed), failed
    assert all(r["distance_travelled"] == pytest.approx(10 / 3.6, rel=0.03) for r in ok)
    lines = (tmp / "out" / "study.csv").read_text().splitlines()
    assert lines[0].split(",")[:4] == ["case", "vehicle.wheels", "run.duration", "units.wheel2.parameters.sprung_load"]
    assert set(KEY_FIGURES) <= set(lines[0].split(",")) and len(lines) == 5
    figures = plot_study(study, rows, tmp / "out")
    assert {p.name for p in figures} == {f"{k}.png" for k in KEY_FIGURES} | {"configurations.png"}


def test_a_study_resumes(small_run, fmu_dir):
    study, _, tmp = small_run
    messages = []
    rows = run_study(study, tmp / "out", workers=2, fmu_dir=fmu_dir, progress=False, log=messages.append)
    assert messages[-1] == "small: 4 cases, 2 already done, 2 to run"  # the failed ones are tried again
    assert len(rows) == 4 and len((tmp / "out" / "study.csv").read_text().splitlines()) == 5


def test_a_sweep_case_equals_the_same_case_run_alone(small_run, fmu_dir):
    _, rows, tmp = small_run
    case = next(r for r in rows if r["status"] == "ok")
    folder = tmp / "out" / "cases" / case["case"]
    alone = run_scenario(load_scenario(folder / "scenario.toml"), tmp / "alone", fmu_dir=fmu_dir, progress=False, figures="none")
    assert alone.status == "ok"
    assert (tmp / "alone" / "results.csv").read_bytes() == (folder / "run" / "results.csv").read_bytes()


@pytest.mark.slow
def test_the_thesis_comparison_study(tmp_path, fmu_dir, monkeypatch):
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    assert main(["sweep", str(STUDIES / "thesis_comparison.toml"), "--out", str(tmp_path / "cmp"), "--workers", "2", "--quiet"]) == 0
    study = load_study(STUDIES / "thesis_comparison.toml")
    assert len(study.cases) == 6
    rows = (tmp_path / "cmp" / "study.csv").read_text().splitlines()
    assert len(rows) == 7
    assert (tmp_path / "cmp" / "figures" / "peak_yaw_rate_deg_s.png").is_file()
    assert (tmp_path / "cmp" / "figures" / "configurations.png").is_file()


@pytest.mark.slow
def test_the_soil_monte_carlo_study(tmp_path, fmu_dir, monkeypatch):
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    assert main(["sweep", str(STUDIES / "soil_monte_carlo.toml"), "--out", str(tmp_path / "mc"), "--workers", "2", "--quiet"]) == 0
    lines = (tmp_path / "mc" / "study.csv").read_text().splitlines()
    assert len(lines) == 51 and (tmp_path / "mc" / "figures" / "distance_travelled.png").is_file()


def test_monte_carlo_draws_are_seeded_and_in_range():
    a = load_study(STUDIES / "soil_monte_carlo.toml")
    b = load_study(STUDIES / "soil_monte_carlo.toml")
    assert a.cases == b.cases and len(a.cases) == 50
    assert all(30.0 <= c["soil.friction_angle_deg"] <= 40.0 and 100.0 <= c["soil.cohesion"] <= 250.0 for c in a.cases)


def test_a_study_sets_keys_in_every_case(tmp_path):
    f = tmp_path / "set.toml"
    f.write_text(f'base = "{SCENARIO_DIR / "grade_climb.toml"}"\n[set]\n"run.duration" = 7.0\n"drivetrain.hotel_load" = 900.0\n'
                 '[grid]\n"vehicle.wheels" = [4, 6]\n')
    study = load_study(f)
    assert study.axes == ["vehicle.wheels"] and len(study.cases) == 2
    for values in study.cases:
        scenario = scenario_from_data(case_data(study, values), study.base_file)
        assert scenario.duration == 7.0 and scenario.drivetrain["battery"]["hotel_load"] == 900.0
        assert scenario.n_wheels == values["vehicle.wheels"]


@pytest.mark.parametrize("text, expected", [
    ('colour = 1\nbase = "x"', "colour: unknown key"),
    ("name = 'x'", "base: missing; expected the path of the base scenario file"),
    (f'base = "{SCENARIO_DIR / "front_steer.toml"}"\n[grid]\n"vehicle.wheels" = [5]', 'case {"vehicle.wheels": 5}: vehicle.wheels: expected an even wheel count >= 4, got 5'),
    (f'base = "{SCENARIO_DIR / "front_steer.toml"}"\n[grid]\n"vehicle.wheels" = []', "grid.vehicle.wheels: expected a non-empty list of values"),
    (f'base = "{SCENARIO_DIR / "front_steer.toml"}"\n[monte_carlo]\ndraws = 0', "monte_carlo.draws: expected a positive integer, got 0"),
    (f'base = "{SCENARIO_DIR / "front_steer.toml"}"\n[monte_carlo]\ndraws = 3\n[monte_carlo.uniform]\n"soil.cohesion" = [5.0, 1.0]',
     "monte_carlo.uniform.soil.cohesion: expected [low, high] with low <= high"),
    (f'base = "{SCENARIO_DIR / "front_steer.toml"}"\n[grid]\n"run.duration.x" = [1]', "key run.duration.x: passes through a value of the base scenario that is not a table"),
    (f'base = "{SCENARIO_DIR / "front_steer.toml"}"\nset = 3', "set: expected a table of key = value, set in every case"),
    (f'base = "{SCENARIO_DIR / "front_steer.toml"}"\n[set]\n"run.duration.x" = 1', "set.run.duration.x: passes through a value of the base scenario"),
    (f'base = "{SCENARIO_DIR / "front_steer.toml"}"\n[set]\n"driver.slip_target" = 0.3', "driver.slip_target: a traction-control setting needs"),
])
def test_malformed_studies(tmp_path, text, expected):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ScenarioError) as info:
        load_study(f)
    assert str(info.value).startswith(f"{f}: ") and expected in str(info.value)
