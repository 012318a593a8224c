"""Fuzzing what scenario and study files feed the new sections: any value in any of their keys
either makes a valid scenario or stops with one ScenarioError line naming the file — never
another exception, never a traceback (hypothesis), and a corpus of malformed files through the
command line: exit code 2, one line, nothing written."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from orchestrator.apps.cli import main
from orchestrator.apps.scenario import ScenarioError, scenario_from_data
from orchestrator.apps.study import load_study

FILE = Path("/fuzz/scenario.toml")
BASE = {"vehicle": {"wheels": 6}, "run": {"duration": 1.0}}

# TOML-like values: what a user can write in a file, and a bit more
scalars = st.one_of(st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=True, allow_infinity=True),
                    st.text(max_size=12), st.sampled_from(["ackermann", "skid", "point_turn", "crab", "passive", "skyhook", "hybrid"]))
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=5), st.dictionaries(st.text(max_size=8), inner, max_size=3)),
                      max_leaves=12)
SECTIONS = {
    ("inputs", "path"): ["points", "file", "lookahead", "extra"],
    ("inputs", "yaw_rate"): ["times", "values_deg", "values", "interpolation"],
    ("inputs", "speed"): ["times", "values_kmh"],
    ("suspension",): ["law", "c_min", "c_max", "c_sky", "c_ground", "alpha"],
    ("ride",): ["seats", "start"],
    ("driver",): ["yaw_bandwidth", "heading_gain", "max_steer_deg", "torque_limit", "speed_bandwidth"],
    ("vehicle",): ["steering", "drive", "initial_speed_kmh"],
}


def _put(data: dict, path: tuple[str, ...], key: str, value) -> None:
    node = data
    for part in path:
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            return
    node[key] = value


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(sorted(SECTIONS)), st.integers(0, 5), values), min_size=1, max_size=4))
def test_any_value_in_the_new_sections_is_a_scenario_or_one_error_line(edits):
    data = {"vehicle": dict(BASE["vehicle"]), "run": dict(BASE["run"])}
    for path, k, value in edits:
        keys = SECTIONS[path]
        _put(data, path, keys[k % len(keys)], value)
    try:
        scenario = scenario_from_data(data, FILE)
    except ScenarioError as exc:
        text = str(exc)
        assert "\n" not in text and text.startswith(str(FILE)), text
        return
    # accepted: the system and its inputs must build (or fail as a scenario error, never otherwise)
    try:
        rover = scenario.rover()
        scenario.inputs(rover)
        scenario.system()
    except ScenarioError as exc:
        assert "\n" not in str(exc)
    assert math.isfinite(scenario.duration)


CORPUS = [
    ("path points a string", "inputs.path.points", "[inputs.path]\npoints = 'nowhere'\n"),
    ("path points of three numbers", "inputs.path.points[0]", "[inputs.path]\npoints = [[0.0, 0.0, 1.0], [5.0, 0.0, 1.0]]\n"),
    ("path point NaN", "inputs.path.points[1]", "[inputs.path]\npoints = [[0.0, 0.0], [nan, 1.0]]\n"),
    ("path point a string", "inputs.path.points[1]", "[inputs.path]\npoints = [[0.0, 0.0], ['a', 1.0]]\n"),
    ("path both forms", "inputs.path.points", "[inputs.path]\npoints = [[0.0, 0.0], [9.0, 0.0]]\nfile = 'p.csv'\n"),
    ("path neither form", "inputs.path.points", "[inputs.path]\nlookahead = 2.0\n"),
    ("path lookahead zero", "inputs.path.lookahead", "[inputs.path]\npoints = [[0.0, 0.0], [9.0, 0.0]]\nlookahead = 0.0\n"),
    ("path lookahead a string", "inputs.path.lookahead", "[inputs.path]\npoints = [[0.0, 0.0], [9.0, 0.0]]\nlookahead = 'far'\n"),
    ("path unknown key", "inputs.path.speed", "[inputs.path]\npoints = [[0.0, 0.0], [9.0, 0.0]]\nspeed = 3.0\n"),
    ("path file a directory", "is not a file", "[inputs.path]\nfile = '.'\n"),
    ("path file one column", "line 1", "[inputs.path]\nfile = 'one.csv'\n"),
    ("path file empty", "at least two points", "[inputs.path]\nfile = 'empty.csv'\n"),
    ("yaw rate both forms", "inputs.yaw_rate.values_deg", "[vehicle]\nsteering = 'skid'\n[inputs.yaw_rate]\ntimes = [0.0]\nvalues = [0.1]\nvalues_deg = [3.0]\n"),
    ("yaw rate too fast", "inputs.yaw_rate.values_deg[0]", "[vehicle]\nsteering = 'skid'\n[inputs.yaw_rate]\ntimes = [0.0]\nvalues_deg = [400.0]\n"),
    ("yaw rate times decreasing", "inputs.yaw_rate.times[1]", "[vehicle]\nsteering = 'skid'\n[inputs.yaw_rate]\ntimes = [1.0, 0.0]\nvalues_deg = [3.0, 0.0]\n"),
    ("yaw rate lengths differ", "as many values as times", "[vehicle]\nsteering = 'skid'\n[inputs.yaw_rate]\ntimes = [0.0, 1.0]\nvalues_deg = [3.0]\n"),
    ("skid with a yaw rate and a path", "inputs.path", "[vehicle]\nsteering = 'skid'\n[inputs.yaw_rate]\ntimes = [0.0]\nvalues_deg = [3.0]\n"
                                        "[inputs.path]\npoints = [[0.0, 0.0], [9.0, 0.0]]\n"),
    ("suspension law a number", "suspension.law", "[suspension]\nlaw = 3\n"),
    ("suspension negative c_min", "suspension.c_min", "[suspension]\nlaw = 'skyhook'\nc_min = -1.0\n"),
    ("suspension unknown key", "suspension.gain", "[suspension]\nlaw = 'skyhook'\ngain = 3.0\n"),
    ("suspension alpha a string", "suspension.alpha", "[suspension]\nlaw = 'hybrid'\nalpha = 'half'\n"),
    ("ride seats empty", "ride.seats", "[ride]\nseats = []\n"),
    ("ride five seats", "1 to 4", "[ride]\nseats = [[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0]]\n"),
    ("ride seat infinite", "ride.seats[0]", "[ride]\nseats = [[inf, 0.0, 0.0]]\n"),
    ("ride start after the end", "ride.start", "[ride]\nstart = 5.0\n"),
    ("ride start negative", "ride.start", "[ride]\nstart = -1.0\n"),
    ("driver max steer 95 deg", "driver.max_steer_deg", "[inputs.path]\npoints = [[0.0, 0.0], [9.0, 0.0]]\n[driver]\nmax_steer_deg = 95.0\n"),
    ("driver heading gain without a yaw hold", "driver.heading_gain", "[driver]\nheading_gain = 1.0\n"),
    ("driver max steer without a path", "driver.max_steer_deg", "[driver]\nmax_steer_deg = 30.0\n"),
    ("units suspension unknown", "units.damper", "[units.damper]\nfmu = 'default'\n"),
    ("steering a number", "vehicle.steering", "[vehicle]\nsteering = 4\n"),
    ("yaw rate with crab", "inputs.yaw_rate", "[vehicle]\nsteering = 'crab'\n[inputs.yaw_rate]\ntimes = [0.0]\nvalues_deg = [3.0]\n"),
]


@pytest.mark.parametrize("label, expected, section", CORPUS, ids=[c[0] for c in CORPUS])
def test_a_malformed_scenario_stops_with_one_line(label, expected, section, tmp_path, capsys):
    (tmp_path / "one.csv").write_text("1,2,3\n4,5,6\n")
    (tmp_path / "empty.csv").write_text("")
    f = tmp_path / "bad.toml"
    vehicle = "" if section.startswith("[vehicle]") else "[vehicle]\nwheels = 6\n"
    text = vehicle + section.replace("[vehicle]\n", "[vehicle]\nwheels = 6\n") + "[run]\nduration = 1.0\n"
    f.write_text(text)
    assert main(["run", str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 2, label
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(f) in err and expected in err, err
    assert not (tmp_path / "out").exists()


STUDIES = [
    ("figures not a list", 'figures = "motor_energy"\n'),
    ("unknown figure", 'figures = ["comfort"]\n'),
    ("empty figures", "figures = []\n"),
    ("a per-seat figure of seat 9", 'figures = ["seat9_awz"]\n'),
    ("a grid value the scenario refuses", '[grid]\n"suspension.law" = ["passive", "magic"]\n'),
    ("a grid path the scenario refuses", '[grid]\n"inputs.path.lookahead" = [0.0]\n'),
]


@pytest.mark.parametrize("label, extra", STUDIES, ids=[s[0] for s in STUDIES])
def test_a_malformed_study_stops_with_one_line(label, extra, tmp_path, capsys):
    scenarios = Path(__file__).resolve().parent.parent / "scenarios"
    f = tmp_path / "study.toml"
    f.write_text(f'name = "bad"\nbase = "{scenarios / "turn_comparison.toml"}"\n' + extra)
    with pytest.raises(ScenarioError) as info:
        load_study(f)
    assert "\n" not in str(info.value) and str(f) in str(info.value)
    assert main(["sweep", str(f), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(f) in err, err
    assert not (tmp_path / "out").exists()
