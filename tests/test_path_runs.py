"""Steering architectures and the closed-loop driver on real runs of the FMUs: a point turn in
place, skid steering on the yaw-rate hold, pure pursuit through a slalom and the 90 deg turn,
the monolithic reference, and bad input."""

import math

import numpy as np
import pytest

from orchestrator.apps.cli import main

from .runs import run_named


def test_point_turn_rotates_90_deg_in_place(fmu_dir, tmp_path):
    outcome, r = run_named("point_turn", tmp_path / "run", fmu_dir)
    assert math.degrees(r["chassis.yaw"][-1]) == pytest.approx(90.0, abs=0.5)
    assert float(np.max(np.hypot(r["chassis.X"], r["chassis.Y"]))) < 0.1
    # the two sides driven opposite: the left wheels back, the right ones forward
    assert np.all(r["wheel1.torque"][r.time > 5.0] < 0.0) and np.all(r["wheel2.torque"][r.time > 5.0] > 0.0)
    assert outcome.summary["key_figures"]["peak_yaw_rate_deg_s"] > 5.5


def test_skid_steering_holds_the_commanded_yaw_rate(fmu_dir, tmp_path):
    outcome, r = run_named("skid_turn", tmp_path / "run", fmu_dir, duration=20.0)
    steady = r.time > 15.0
    assert float(np.mean(r["chassis.yaw_rate"][steady])) == pytest.approx(math.radians(3.0), rel=0.05)
    assert float(np.mean(r["chassis.vx"][steady])) == pytest.approx(5.0 / 3.6, rel=0.01)
    # no wheel steered; the right (outer) side pushes, the left holds back
    assert np.all(r["wheel1.steer"] == 0.0)
    assert float(np.mean(r["wheel2.torque"][steady])) > float(np.mean(r["wheel1.torque"][steady])) + 100.0
    # the heading follows the integral of the commanded rate (3 deg/s from 2 s)
    assert math.degrees(r["chassis.yaw"][-1]) == pytest.approx(3.0 * 18.0, abs=0.5)


@pytest.mark.slow
def test_slalom_path_is_followed_within_a_third_of_a_metre(fmu_dir, tmp_path):
    outcome, r = run_named("slalom_path", tmp_path / "run", fmu_dir)
    figures = outcome.summary["key_figures"]
    assert figures["cross_track_rms"] < 0.3
    # through every gate: X = 15, 30, ..., 75 m, alternately 2 m left and right
    for k, x_gate in enumerate((15.0, 30.0, 45.0, 60.0, 75.0)):
        y_at_gate = float(np.interp(x_gate, r["chassis.X"], r["chassis.Y"]))
        assert y_at_gate == pytest.approx(2.0 * (-1) ** k, abs=0.5)
    assert float(np.max(np.abs(r["driver.cross_track_error"]))) == pytest.approx(figures["cross_track_max"])


@pytest.mark.slow
def test_skid_steering_costs_more_energy_than_ackermann_for_the_same_turn(fmu_dir, tmp_path):
    energy = {}
    for steering in ("ackermann", "skid"):
        outcome, r = run_named("turn_comparison", tmp_path / steering, fmu_dir, steering=steering)
        figures = outcome.summary["key_figures"]
        assert figures["final_heading_deg"] == pytest.approx(90.0, abs=2.0)
        assert figures["cross_track_rms"] < 0.3
        energy[steering] = figures["motor_energy"]
    assert energy["skid"] > 1.5 * energy["ackermann"], energy


@pytest.mark.slow
@pytest.mark.parametrize("name, steering", [("turn_comparison", "ackermann"), ("turn_comparison", "skid"), ("point_turn", "point_turn")])
def test_closed_loop_driver_against_the_reference(name, steering, fmu_dir, tmp_path):
    _, ref = run_named(name, tmp_path / "reference", fmu_dir, reference=True, steering=steering)
    _, co = run_named(name, tmp_path / "cosim", fmu_dir, steering=steering)
    errors = {}
    for signal in ("chassis.X", "chassis.Y", "chassis.yaw"):
        expected = ref[signal]
        if np.ptp(expected) < 1e-3:
            continue  # a signal that does not move has no range to measure against
        got = np.interp(ref.time, co.time, co[signal])
        errors[signal] = 100.0 * float(np.max(np.abs(got - expected)) / np.ptp(expected))
    assert max(errors.values()) < 0.1, errors
    # the speed hold keeps v_x within a range of 0.02 m/s: measured against the speed it holds (or 1 m/s at rest)
    speed = max(float(np.max(np.abs(ref["chassis.vx"]))), 1.0)
    assert float(np.max(np.abs(np.interp(ref.time, co.time, co["chassis.vx"]) - ref["chassis.vx"]))) < 1e-3 * speed
    steer = np.interp(ref.time, co.time, co["wheel1.steer"]) - ref["wheel1.steer"]
    assert float(np.max(np.abs(steer))) < 1e-3  # [rad]


BAD_DRIVER = [
    ("path of one point", "[vehicle]\nwheels = 6\nsteering = 'ackermann'\n", "[inputs.path]\npoints = [[0.0, 0.0]]\n",
     "inputs.path.points", "at least two points"),
    ("repeated waypoint", "[vehicle]\nwheels = 6\nsteering = 'ackermann'\n", "[inputs.path]\npoints = [[0.0, 0.0], [5.0, 0.0], [5.0, 0.0]]\n",
     "inputs.path.points", "apart"),
    ("path shorter than the look-ahead", "[vehicle]\nwheels = 6\nsteering = 'ackermann'\n",
     "[inputs.path]\npoints = [[0.0, 0.0], [3.0, 0.0]]\nlookahead = 4.0\n", "inputs.path.points", "look-ahead"),
    ("unknown steering", "[vehicle]\nwheels = 6\nsteering = 'tank'\n", "", "vehicle.steering", "one of"),
    ("skid with a steering input", "[vehicle]\nwheels = 6\nsteering = 'skid'\n", "[inputs.steer]\ntimes = [0.0]\nvalues_deg = [5.0]\n",
     "inputs.steer.values_deg", "torque difference"),
    ("yaw rate with ackermann", "[vehicle]\nwheels = 6\nsteering = 'ackermann'\n", "[inputs.yaw_rate]\ntimes = [0.0]\nvalues_deg = [3.0]\n",
     "inputs.yaw_rate", "skid"),
    ("point turn on a path", "[vehicle]\nwheels = 6\nsteering = 'point_turn'\n", "[inputs.path]\npoints = [[0.0, 0.0], [30.0, 0.0]]\n",
     "inputs.path.points", "cannot follow a path"),
    ("path and steering input", "[vehicle]\nwheels = 6\nsteering = 'ackermann'\n",
     "[inputs.path]\npoints = [[0.0, 0.0], [30.0, 0.0]]\n[inputs.steer]\ntimes = [0.0]\nvalues_deg = [5.0]\n", "inputs.path", "without [inputs.steer]"),
    ("missing path file", "[vehicle]\nwheels = 6\nsteering = 'ackermann'\n", "[inputs.path]\nfile = 'nowhere.csv'\n", "inputs.path.file", "does not exist"),
    ("bad row in a path file", "[vehicle]\nwheels = 6\nsteering = 'ackermann'\n", "[inputs.path]\nfile = 'bad.csv'\n", "inputs.path.file", "line 3"),
    ("yaw setting without a yaw hold", "[vehicle]\nwheels = 6\n", "[driver]\nyaw_bandwidth = 2.0\n", "driver.yaw_bandwidth", "[inputs.yaw_rate]"),
]


@pytest.mark.parametrize("label, vehicle, section, key, expected", BAD_DRIVER, ids=[b[0] for b in BAD_DRIVER])
def test_bad_driver_input(label, vehicle, section, key, expected, tmp_path, capsys):
    (tmp_path / "bad.csv").write_text("X,Y\n0,0\n10,zero\n")
    f = tmp_path / "bad.toml"
    f.write_text(vehicle + "[run]\nduration = 1.0\n" + section)
    assert main(["run", str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(f) in err and key in err and expected in err, err
    assert not (tmp_path / "out").exists()
