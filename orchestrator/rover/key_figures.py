"""Key figures of a run, for its summary and for comparisons, accumulated as the samples come
(a long run is held nowhere in memory) or computed from a whole result. With a drivetrain, the energy
balance (model §13): battery_energy = drive_energy + loss_energy + hotel_energy - regen_energy + battery_loss_energy."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..cosim.observers import replay
from ..cosim.results import RunResult

_BLOCK = 1024  # samples folded in at a time
_SLOWEST_TURN = 1e-4  # [rad/s] the lowest band of |yaw rate| of the turning-radius fit
_BAND = 1.05  # ratio of a band's upper to its lower |yaw rate|


class KeyFigures:
    """Distance travelled [m], final position [m], heading [deg] and speed [m/s], peak yaw
    rate [deg/s], min/max wheel load [N], peak sinkage [m], peak |slip| [-], peak and mean
    |slip angle| [deg] (the mean over wheels and samples), the energy the motors delivered,
    the integral of sum(T omega) [J] (trapezoids between samples), in all and per wheel,
    that energy per metre travelled [J/m], the peak |motor torque| [N m] in all and per
    wheel, the final sum of the motor torques [N m], the r.m.s. and largest |cross-track
    error| of a followed path [m] and, once the heading has turned by 30 deg or more, the
    turning radius [m]: the radius of the least-squares circle through the CoG path where
    the rover turned at its most frequent |yaw rate| (within 10 %; turning samples only,
    those above a tenth of the peak): the steady part of a turn, whatever straights,
    entries and overshoots come before and after. Where the wheels' suspension elements are
    recorded (model §14): the stop contacts (each time a wheel enters a stop, in all), the peak
    |stop force| [N], the largest compression and extension per wheel [m] (the travel used) and
    the peak |jerk| d(a_z)/dt at the seats [m/s^3] (differences between samples); with actuators the
    energy they drew [J] and their peak power per wheel [W]. Given ``tilt_from`` [s] (a run with a
    suspension controller: its settling time), the largest and the mean tilt of the cabin against
    local gravity from then on [deg] (:func:`cabin_tilt`).

    A recorder consumer: :meth:`start` with the signal names, :meth:`add` each sample.
    """

    def __init__(self, n_wheels: int, tilt_from: float | None = None) -> None:
        self.n_wheels = n_wheels
        self.tilt_from = tilt_from
        self._tilt_sum = 0.0
        self._tilt_samples = 0
        self._rows: list[np.ndarray] = []
        self._times: list[float] = []
        self._first: float | None = None
        self._last: tuple[float, np.ndarray] | None = None
        self._distance = 0.0
        self._energy = 0.0
        self._peaks: dict[str, float] = {}
        self._circles: dict[int, np.ndarray] = {}  # per band of |yaw rate|: normal equations of the circle through the CoG path
        self._wheel_energy = np.zeros(n_wheels)
        self._slip_angle_sum = 0.0
        self._samples = 0
        self._cross_track_squares = 0.0
        self._first_yaw: float | None = None

    def start(self, names: Sequence[str]) -> None:
        index = {n: i for i, n in enumerate(names)}
        self._index = index
        wheels = range(1, self.n_wheels + 1)
        self._columns = {v: [index[f"wheel{i}.{v}"] for i in wheels if f"wheel{i}.{v}" in index] for v in ("wheel_load", "sinkage", "slip")}
        self._power = [(index[f"wheel{i}.torque"], index[f"wheel{i}.omega"]) for i in wheels
                       if f"wheel{i}.torque" in index and f"wheel{i}.omega" in index]
        self._torque = [index[f"wheel{i}.torque"] for i in wheels if f"wheel{i}.torque" in index]
        self._slip_angle = [index[f"wheel{i}.slip_angle"] for i in wheels if f"wheel{i}.slip_angle" in index]
        self._motors = [i for i in wheels if f"motor{i}.power" in index]
        self._travel = [(i, index[f"wheel{i}.compression"], index[f"wheel{i}.stop_force"]) for i in wheels
                        if f"wheel{i}.compression" in index and f"wheel{i}.stop_force" in index]
        self._seat_az = [index[name] for name in names if name.startswith("chassis.seat") and name.endswith(".az")]
        self._stop_contacts = 0
        self._actuators = [(i, index[f"wheel{i}.actuator_power"], index[f"wheel{i}.actuator_energy"]) for i in wheels
                           if f"wheel{i}.actuator_power" in index and f"wheel{i}.actuator_energy" in index]
        attitude = ("chassis.pitch", "chassis.roll", "terrain.grade_pitch", "terrain.grade_roll")
        self._attitude = [index.get(name) for name in attitude] if self.tilt_from is not None and all(a in index for a in attitude[:2]) else None

    def add(self, t: float, row: np.ndarray) -> None:
        self._times.append(t)
        self._rows.append(row.copy())
        if len(self._rows) >= _BLOCK:
            self._fold()

    def _fold(self) -> None:
        if not self._rows:
            return
        t = np.array(self._times)
        rows = np.array(self._rows)
        if self._last is not None:  # join to the previous block
            t = np.concatenate([[self._last[0]], t])
            rows = np.vstack([self._last[1], rows])
        elif self._first is None:
            self._first = float(t[0])
        ix = self._index
        fresh = slice(1 if self._last is not None else 0, None)  # the joined sample of a previous block is counted once
        if "chassis.X" in ix and "chassis.Y" in ix:
            x, y = rows[:, ix["chassis.X"]], rows[:, ix["chassis.Y"]]
            self._distance += float(np.sum(np.hypot(np.diff(x), np.diff(y))))
            if "chassis.yaw_rate" in ix:
                self._add_circle(x[fresh], y[fresh], rows[fresh, ix["chassis.yaw_rate"]])
        self._samples += len(rows[fresh])
        if self._slip_angle:
            self._slip_angle_sum += float(np.abs(rows[fresh][:, self._slip_angle]).mean(axis=1).sum())
            self._peak("slip_angle", float(np.abs(rows[:, self._slip_angle]).max()))
        if self._torque:
            torques = np.abs(rows[:, self._torque]).max(axis=0)
            for i, value in enumerate(torques):
                self._peak(f"torque{i}", float(value))
        if self._motors:
            self._peak("motor_power", float(np.abs(rows[:, [ix[f"motor{i}.power"] for i in self._motors]]).max()))
        if self._travel:
            self._fold_travel(t, rows)
        for i, power, _ in self._actuators:
            self._peak(f"actuator_power{i}", float(rows[:, power].max()))
        if self._attitude is not None:
            settled = (t >= self.tilt_from)[fresh]
            if settled.any():
                pitch, roll, grade_pitch, grade_roll = (np.zeros(int(settled.sum())) if j is None else rows[fresh][settled, j]
                                                        for j in self._attitude)
                tilt = cabin_tilt(pitch, roll, grade_pitch, grade_roll)
                self._peak("cabin_tilt", float(tilt.max()))
                self._tilt_sum += float(tilt.sum())
                self._tilt_samples += len(tilt)
        if "driver.cross_track_error" in ix:
            error = rows[:, ix["driver.cross_track_error"]]
            self._cross_track_squares += float(np.sum(error[fresh] ** 2))
            self._peak("cross_track", float(np.abs(error).max()))
        if "chassis.yaw" in ix and self._first_yaw is None:
            self._first_yaw = float(rows[0, ix["chassis.yaw"]])
        if "chassis.yaw_rate" in ix:
            r = rows[:, ix["chassis.yaw_rate"]]
            peak = float(r[np.argmax(np.abs(r))])
            if abs(peak) > abs(self._peaks.get("yaw_rate", 0.0)):
                self._peaks["yaw_rate"] = peak
        for name, cols in self._columns.items():
            if cols:
                block = rows[:, cols]
                for label, value, better in ((f"min_{name}", block.min(), min), (f"max_{name}", block.max(), max),
                                             (f"abs_{name}", np.abs(block).max(), max)):
                    self._peaks[label] = better(self._peaks.get(label, float(value)), float(value))
        if self._power and len(t) > 1:
            power = np.array([rows[:, a] * rows[:, b] for a, b in self._power])
            wheel_energy = np.sum(0.5 * (power[:, 1:] + power[:, :-1]) * np.diff(t), axis=1)
            self._wheel_energy[: len(wheel_energy)] += wheel_energy
            self._energy += float(np.sum(0.5 * (power.sum(axis=0)[1:] + power.sum(axis=0)[:-1]) * np.diff(t)))
        self._last = (float(t[-1]), rows[-1].copy())
        self._rows.clear()
        self._times.clear()

    def _fold_travel(self, t: np.ndarray, rows: np.ndarray) -> None:
        """Stop contacts, stop forces, travel used and the seats' jerk of a block (its first row the previous block's last)."""
        in_stop = rows[:, [stop for _, _, stop in self._travel]] != 0.0
        self._stop_contacts += int(np.sum(in_stop[1:] & ~in_stop[:-1]))
        if self._last is None:
            self._stop_contacts += int(np.sum(in_stop[0]))
        self._peak("stop_force", float(np.abs(rows[:, [stop for _, _, stop in self._travel]]).max()))
        for i, compression, _ in self._travel:
            self._peak(f"bump_used{i}", float(rows[:, compression].max()))
            self._peak(f"rebound_used{i}", float(0.0 - rows[:, compression].min()))  # 0.0, not -0.0, where none was used
        if self._seat_az and len(t) > 1:
            jerk = np.diff(rows[:, self._seat_az], axis=0) / np.diff(t)[:, None]
            self._peak("seat_jerk", float(np.abs(jerk).max()))

    def _peak(self, name: str, value: float) -> None:
        self._peaks[name] = max(self._peaks.get(name, value), value)

    def _add_circle(self, x: np.ndarray, y: np.ndarray, yaw_rate: np.ndarray) -> None:
        # x^2 + y^2 + a x + b y + c = 0 (Kasa's fit), summed per band of |yaw rate| 5 % wide
        bands = np.floor(np.log(np.maximum(np.abs(yaw_rate), _SLOWEST_TURN) / _SLOWEST_TURN) / math.log(_BAND)).astype(int)
        for band in np.unique(bands):
            chosen = bands == band
            design = np.column_stack([x[chosen], y[chosen], np.ones(int(chosen.sum()))])
            normal = self._circles.setdefault(int(band), np.zeros((3, 4)))
            normal[:, :3] += design.T @ design
            normal[:, 3] -= design.T @ (x[chosen] ** 2 + y[chosen] ** 2)

    def _turning_radius(self, final_yaw: float) -> float | None:
        """The radius [m] of the least-squares circle through the CoG path where the rover turned at
        its most frequent |yaw rate| (within 10 %), once the heading has turned 30 deg."""
        if self._first_yaw is None or abs(final_yaw - self._first_yaw) < math.radians(30.0) or not self._circles:
            return None
        lowest = math.log(0.1 * abs(self._peaks.get("yaw_rate", 0.0)) / _SLOWEST_TURN) / math.log(_BAND)
        turning = {band: n for band, n in self._circles.items() if band >= lowest}
        if not turning:
            return None
        mode = max(turning, key=lambda band: turning[band][2, 2])  # the sample count is the normal matrix' last diagonal term
        normal = sum((n for band, n in turning.items() if abs(band - mode) <= 2), np.zeros((3, 4)))
        return _circle_radius(normal)

    def figures(self) -> dict[str, float]:
        self._fold()
        if self._last is None:
            return {"duration": 0.0}
        t_end, last = self._last
        ix, peaks = self._index, self._peaks
        figures: dict[str, float] = {"duration": t_end - self._first}
        if "chassis.X" in ix and "chassis.Y" in ix:
            figures.update(distance_travelled=self._distance, final_X=float(last[ix["chassis.X"]]), final_Y=float(last[ix["chassis.Y"]]))
        if "chassis.yaw" in ix:
            figures["final_heading_deg"] = math.degrees(float(last[ix["chassis.yaw"]]))
            radius = self._turning_radius(float(last[ix["chassis.yaw"]]))
            if radius is not None:
                figures["turning_radius"] = radius
        if "yaw_rate" in peaks:
            figures["peak_yaw_rate_deg_s"] = math.degrees(peaks["yaw_rate"])
        if "chassis.vx" in ix:
            figures["final_vx"] = float(last[ix["chassis.vx"]])
        if "min_wheel_load" in peaks:
            figures.update(min_wheel_load=peaks["min_wheel_load"], max_wheel_load=peaks["max_wheel_load"])
        if "max_sinkage" in peaks:
            figures["peak_sinkage"] = peaks["max_sinkage"]
        if "abs_slip" in peaks:
            figures["peak_slip"] = peaks["abs_slip"]
        if self._slip_angle and self._samples:
            figures.update(peak_slip_angle_deg=math.degrees(peaks["slip_angle"]),
                           mean_slip_angle_deg=math.degrees(self._slip_angle_sum / self._samples))
        if "cross_track" in peaks and self._samples:
            figures.update(cross_track_rms=math.sqrt(self._cross_track_squares / self._samples), cross_track_max=peaks["cross_track"])
        if self._torque:
            torques = [peaks[f"torque{i}"] for i in range(len(self._torque))]
            figures["peak_motor_torque"] = max(torques)
            figures.update({f"peak_torque_wheel{i}": v for i, v in enumerate(torques, start=1)})
        if self._power and figures["duration"] > 0:
            figures["motor_energy"] = self._energy
            figures.update({f"motor_energy_wheel{i}": float(v) for i, v in enumerate(self._wheel_energy[: len(self._power)], start=1)})
            figures["final_drive_torque"] = float(sum(last[a] for a, _ in self._power))
        if self._columns["slip"]:
            figures["final_peak_slip"] = float(np.abs(last[self._columns["slip"]]).max())
            if self._distance > 0.0:
                figures["energy_per_metre"] = self._energy / self._distance
        if "battery.battery_energy" in ix:
            figures.update(self._drivetrain(last))
        if self._travel:
            figures.update(stop_contacts=float(self._stop_contacts), peak_stop_force=peaks["stop_force"])
            if "seat_jerk" in peaks:
                figures["peak_seat_jerk"] = peaks["seat_jerk"]
            figures.update({f"bump_used_wheel{i}": peaks[f"bump_used{i}"] for i, _, _ in self._travel})
            figures.update({f"rebound_used_wheel{i}": peaks[f"rebound_used{i}"] for i, _, _ in self._travel})
        if self._actuators:
            figures["actuator_energy"] = float(sum(last[energy] for _, _, energy in self._actuators))
            powers = {i: peaks[f"actuator_power{i}"] for i, _, _ in self._actuators}
            figures["peak_actuator_power"] = max(powers.values())
            figures.update({f"peak_actuator_power_wheel{i}": v for i, v in powers.items()})
        if self._tilt_samples:
            figures.update(cabin_tilt_max_deg=math.degrees(peaks["cabin_tilt"]),
                           cabin_tilt_mean_deg=math.degrees(self._tilt_sum / self._tilt_samples))
        return figures

    def _drivetrain(self, last: np.ndarray) -> dict[str, float]:
        """The energy balance of the motors and the battery at the last sample (their own integrals), model §13."""
        ix = self._index

        def motors(name: str) -> float:
            return float(sum(last[ix[f"motor{i}.{name}"]] for i in self._motors if f"motor{i}.{name}" in ix))

        battery = {name: float(last[ix[f"battery.{name}"]]) for name in ("battery_energy", "hotel_energy", "brake_energy",
                                                                            "resistive_loss_energy", "soc", "energy_left") if f"battery.{name}" in ix}
        out = {"battery_energy": battery["battery_energy"], "drive_energy": motors("drive_energy"), "loss_energy": motors("loss_energy"),
               "hotel_energy": battery.get("hotel_energy", math.nan), "regen_energy": motors("generated_energy") - battery.get("brake_energy", 0.0),
               "brake_energy": battery.get("brake_energy", math.nan), "battery_loss_energy": battery.get("resistive_loss_energy", math.nan),
               "final_soc": battery.get("soc", math.nan)}
        if self._motors:
            out["peak_motor_power"] = self._peaks.get("motor_power", 0.0)
            for name in ("time_at_torque_limit", "time_above_base_speed"):
                if f"motor{self._motors[0]}.{name}" in ix:
                    out[name] = float(max(last[ix[f"motor{i}.{name}"]] for i in self._motors))
        if self._distance > 0.0:
            per_km = out["battery_energy"] / (self._distance / 1000.0)  # [J/km]
            out["energy_per_km"] = per_km / 3600.0  # [Wh/km]
            if per_km > 0.0 and "energy_left" in battery:
                out["range_left_km"] = battery["energy_left"] / per_km
        return out


FIGURE_NAMES = ("duration", "distance_travelled", "final_X", "final_Y", "final_heading_deg", "turning_radius", "peak_yaw_rate_deg_s",
                "final_vx", "min_wheel_load", "max_wheel_load", "peak_sinkage", "peak_slip", "peak_slip_angle_deg", "mean_slip_angle_deg",
                "cross_track_rms", "cross_track_max", "peak_motor_torque", "motor_energy", "final_drive_torque", "final_peak_slip",
                "energy_per_metre",
                # drivetrain (model §13)
                "battery_energy", "drive_energy", "loss_energy", "hotel_energy", "regen_energy", "brake_energy", "battery_loss_energy",
                "final_soc", "energy_per_km", "range_left_km", "peak_motor_power", "time_at_torque_limit", "time_above_base_speed",
                # suspension elements (model §14)
                "stop_contacts", "peak_stop_force", "peak_seat_jerk", "actuator_energy", "peak_actuator_power",
                "cabin_tilt_max_deg", "cabin_tilt_mean_deg",
                # ride (orchestrator.rover.ride)
                "peak_pitch_rate_deg_s", "peak_roll_rate_deg_s", "wheel_load_variation_max", "wheel_load_variation_mean",
                "ride_awz_max", "ride_av_max", "ride_vdvz_max")
PER_WHEEL_FIGURES = ("peak_torque_wheel", "motor_energy_wheel", "bump_used_wheel", "rebound_used_wheel", "peak_actuator_power_wheel")
PER_SEAT_FIGURES = ("awx", "awy", "awz", "av", "vdvx", "vdvy", "vdvz")  # seat<k>_<figure>


# How a person reads each key figure: its group on the report page, its label, the unit it is shown in and the
# factor from the SI value of summary.json to that unit. Per-wheel and per-seat figures take their stem's row.
GROUPS = ("Motion", "Loads and soil", "Suspension", "Energy", "Ride")
PRESENTATION: dict[str, tuple[str, str, str, float]] = {
    "duration": ("Motion", "duration", "s", 1.0),
    "distance_travelled": ("Motion", "distance travelled", "m", 1.0),
    "final_X": ("Motion", "final X", "m", 1.0),
    "final_Y": ("Motion", "final Y", "m", 1.0),
    "final_heading_deg": ("Motion", "final heading", "deg", 1.0),
    "final_vx": ("Motion", "final speed v_x", "km/h", 3.6),
    "turning_radius": ("Motion", "turning radius", "m", 1.0),
    "peak_yaw_rate_deg_s": ("Motion", "peak yaw rate", "deg/s", 1.0),
    "cross_track_rms": ("Motion", "cross-track error, r.m.s.", "m", 1.0),
    "cross_track_max": ("Motion", "cross-track error, largest", "m", 1.0),
    "min_wheel_load": ("Loads and soil", "smallest wheel load", "N", 1.0),
    "max_wheel_load": ("Loads and soil", "largest wheel load", "N", 1.0),
    "peak_sinkage": ("Loads and soil", "peak sinkage", "mm", 1e3),
    "peak_slip": ("Loads and soil", "peak |slip|", "-", 1.0),
    "final_peak_slip": ("Loads and soil", "largest |slip| at the end", "-", 1.0),
    "peak_slip_angle_deg": ("Loads and soil", "peak |slip angle|", "deg", 1.0),
    "mean_slip_angle_deg": ("Loads and soil", "mean |slip angle|", "deg", 1.0),
    "wheel_load_variation_max": ("Loads and soil", "wheel-load variation std(W)/W0, largest", "-", 1.0),
    "wheel_load_variation_mean": ("Loads and soil", "wheel-load variation std(W)/W0, mean", "-", 1.0),
    "stop_contacts": ("Suspension", "stop contacts, all wheels", "-", 1.0),
    "peak_stop_force": ("Suspension", "peak stop force", "N", 1.0),
    "peak_seat_jerk": ("Suspension", "peak vertical jerk at a seat", "m/s³", 1.0),
    "actuator_energy": ("Suspension", "drawn by the active actuators", "kJ", 1e-3),
    "peak_actuator_power": ("Suspension", "peak power of an actuator", "kW", 1e-3),
    "peak_actuator_power_wheel": ("Suspension", "peak actuator power, wheel", "kW", 1e-3),
    "cabin_tilt_max_deg": ("Suspension", "cabin tilt against gravity, largest after settling", "deg", 1.0),
    "cabin_tilt_mean_deg": ("Suspension", "cabin tilt against gravity, mean after settling", "deg", 1.0),
    "bump_used_wheel": ("Suspension", "bump travel used, wheel", "mm", 1e3),
    "rebound_used_wheel": ("Suspension", "rebound travel used, wheel", "mm", 1e3),
    "peak_motor_torque": ("Energy", "peak motor torque", "N m", 1.0),
    "peak_torque_wheel": ("Energy", "peak torque, wheel", "N m", 1.0),
    "final_drive_torque": ("Energy", "drive torque at the end, all wheels", "N m", 1.0),
    "motor_energy": ("Energy", "mechanical energy at the wheels", "kJ", 1e-3),
    "motor_energy_wheel": ("Energy", "mechanical energy, wheel", "kJ", 1e-3),
    "energy_per_metre": ("Energy", "energy per metre", "J/m", 1.0),
    "battery_energy": ("Energy", "drawn from the battery's cells", "kJ", 1e-3),
    "drive_energy": ("Energy", "given to the wheels by the motors", "kJ", 1e-3),
    "loss_energy": ("Energy", "motor losses", "kJ", 1e-3),
    "hotel_energy": ("Energy", "hotel load", "kJ", 1e-3),
    "regen_energy": ("Energy", "regenerated into the battery", "kJ", 1e-3),
    "brake_energy": ("Energy", "regeneration dissipated by the brakes", "kJ", 1e-3),
    "battery_loss_energy": ("Energy", "battery's internal loss", "kJ", 1e-3),
    "final_soc": ("Energy", "state of charge at the end", "%", 100.0),
    "energy_per_km": ("Energy", "battery energy per km", "Wh/km", 1.0),
    "range_left_km": ("Energy", "range left at this energy per km", "km", 1.0),
    "peak_motor_power": ("Energy", "peak electrical power of a motor", "kW", 1e-3),
    "time_at_torque_limit": ("Energy", "time at the torque limit, most of any motor", "s", 1.0),
    "time_above_base_speed": ("Energy", "time above base speed, most of any motor", "s", 1.0),
    "peak_pitch_rate_deg_s": ("Ride", "peak pitch rate", "deg/s", 1.0),
    "peak_roll_rate_deg_s": ("Ride", "peak roll rate", "deg/s", 1.0),
    "ride_awz_max": ("Ride", "vertical W_k-weighted r.m.s. acceleration, worst seat", "m/s²", 1.0),
    "ride_av_max": ("Ride", "overall vibration total value, worst seat", "m/s²", 1.0),
    "ride_vdvz_max": ("Ride", "vertical vibration dose value, worst seat", "m/s^1.75", 1.0),
    "awx": ("Ride", "W_d-weighted r.m.s. acceleration x", "m/s²", 1.0),
    "awy": ("Ride", "W_d-weighted r.m.s. acceleration y", "m/s²", 1.0),
    "awz": ("Ride", "W_k-weighted r.m.s. acceleration z", "m/s²", 1.0),
    "av": ("Ride", "vibration total value", "m/s²", 1.0),
    "vdvx": ("Ride", "vibration dose value x", "m/s^1.75", 1.0),
    "vdvy": ("Ride", "vibration dose value y", "m/s^1.75", 1.0),
    "vdvz": ("Ride", "vibration dose value z", "m/s^1.75", 1.0),
}


def presentation(name: str) -> tuple[str, str, str, float]:
    """(group, label, unit, factor from SI) of a key figure; a figure this table does not know goes to "Other", in SI."""
    if name in PRESENTATION:
        return PRESENTATION[name]
    if name.startswith("seat") and "_" in name:
        seat, figure = name[4:].split("_", 1)
        if figure in PRESENTATION:
            group, label, unit, factor = PRESENTATION[figure]
            return group, f"seat {seat}: {label}", unit, factor
    stem = name.rstrip("0123456789")
    if stem in PRESENTATION and stem != name:
        group, label, unit, factor = PRESENTATION[stem]
        return group, f"{label} {name[len(stem):]}", unit, factor
    return "Other", name.replace("_", " "), "SI", 1.0


def is_key_figure(name: str) -> bool:
    """Whether a run's key figures can hold a figure of this name (per-wheel ones for wheels 1..12,
    per-seat ones for seats 1..4)."""
    if name in FIGURE_NAMES:
        return True
    if name.startswith("seat") and "_" in name:
        seat, figure = name[4:].split("_", 1)
        return seat.isdigit() and 1 <= int(seat) <= 4 and figure in PER_SEAT_FIGURES
    stem = name.rstrip("0123456789")
    return stem in PER_WHEEL_FIGURES and stem != name and 1 <= int(name[len(stem):]) <= 12


STANDSTILL = 0.01  # [m/s] below this the rover counts as standing (the default v_eps)
SPINNING = 0.95  # |slip| from which a wheel counts as spinning (or locked, braking)


def motion(figures: dict[str, float]) -> str | None:
    """How the run ended: ``moving``, ``stalled`` (standing with torque applied), ``at rest``
    (standing, no torque) or ``sliding back`` (moving against the torque), with
    ``, wheels spinning`` when a wheel's |slip| is at least :data:`SPINNING`; None if unknown."""
    if "final_vx" not in figures:
        return None
    vx = figures["final_vx"]
    torque = figures.get("final_drive_torque", 0.0)
    if abs(vx) < STANDSTILL:
        state = "stalled" if abs(torque) > 1.0 else "at rest"
    else:
        state = "sliding back" if vx * torque < 0.0 else "moving"
    return state + (", wheels spinning" if figures.get("final_peak_slip", 0.0) >= SPINNING else "")


def cabin_tilt(pitch: np.ndarray, roll: np.ndarray, grade_pitch: np.ndarray, grade_roll: np.ndarray) -> np.ndarray:
    """The angle [rad] between the cabin's up axis and the local vertical: the body's pitch and roll
    relative to the ground plane (R_y(pitch) R_x(roll)), the plane's against gravity (model §7: local up
    is (-sin θ_p, cos θ_p sin θ_r, cos θ_p cos θ_r) in the ground's frame)."""
    up = (np.sin(pitch) * np.cos(roll), -np.sin(roll), np.cos(pitch) * np.cos(roll))
    vertical = (-np.sin(grade_pitch), np.cos(grade_pitch) * np.sin(grade_roll), np.cos(grade_pitch) * np.cos(grade_roll))
    cross = (up[1] * vertical[2] - up[2] * vertical[1], up[2] * vertical[0] - up[0] * vertical[2], up[0] * vertical[1] - up[1] * vertical[0])
    return np.arctan2(np.sqrt(sum(c * c for c in cross)), sum(a * b for a, b in zip(up, vertical)))  # exact near 0, where arccos is not


def _circle_radius(normal: np.ndarray) -> float | None:
    try:
        a, b, c = np.linalg.solve(normal[:, :3], normal[:, 3])
    except np.linalg.LinAlgError:
        return None
    squared = a * a / 4.0 + b * b / 4.0 - c
    return float(math.sqrt(squared)) if squared > 0.0 else None


def key_figures(result: RunResult, n_wheels: int, tilt_from: float | None = None) -> dict[str, float]:
    """The :class:`KeyFigures` of a whole result."""
    acc = KeyFigures(n_wheels, tilt_from)
    replay(result, acc)
    return acc.figures()
