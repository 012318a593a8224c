"""Speed of the co-simulation: front steering for 30 s, as medians of several runs.

For each wheel count it prints the wall time, the real-time factor (simulated
s / wall s) and the microseconds per macro step of

- our master running the built FMUs (and, from one instrumented run, the
  share of the wall time spent inside FMU calls, the rest being the master);
- the monolithic reference solver;
- libcosimpy (the Open Simulation Platform's master) running the same FMUs,
  connections and step (steering switched by an override manipulator);
- a floor: the same FMI calls per step as our master makes, on do-nothing
  pythonfmu FMUs with the same ports;

and the ratios between them, all measured in the same run.

    python benchmarks/bench_cosim.py [--wheels 6 8] [--repeats 3] [--step 0.005]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import textwrap
import time
from dataclasses import dataclass
from pathlib import Path

from orchestrator import fmi
from orchestrator.apps.scenario import load_scenario
from orchestrator.rover.reference import simulate_reference
from orchestrator.rover.run import run_cosimulation
from orchestrator.rover.spec import default_fmu_dir
from orchestrator.tools.build import build_fmus, fmus_up_to_date

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "front_steer.toml"


def median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


class CallTimer:
    """Accumulates the wall time spent inside the FMI calls of the master."""

    def __init__(self) -> None:
        self.total = 0.0
        self.calls = 0
        self._saved = {}

    def __enter__(self) -> CallTimer:
        for cls in (fmi.Fmi2Instance, fmi.Fmi3Instance):
            for name in ("set_real", "get_real", "do_step"):
                original = getattr(cls, name)
                self._saved[(cls, name)] = original
                setattr(cls, name, self._wrap(original))
        return self

    def _wrap(self, original):
        def timed(*args):
            t0 = time.perf_counter()
            try:
                return original(*args)
            finally:
                self.total += time.perf_counter() - t0
                self.calls += 1

        return timed

    def __exit__(self, *exc) -> None:
        for (cls, name), original in self._saved.items():
            setattr(cls, name, original)


def ours(scenario, fmu_dir: Path, step: float):
    system = scenario.system(fmu_dir)
    inputs = scenario.inputs(system.rover)
    return lambda: run_cosimulation(system, inputs, stop_time=scenario.duration, step_size=step, output_interval=scenario.output_interval)


def libcosim_runner(scenario, fmu_dir: Path, step: float):
    """The same FMUs, connections, parameters and step under libcosim."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimSlave import CosimLocalSlave

    from orchestrator.fmi import FmuFile

    log_output_level(CosimLogLevel.ERROR)
    system = scenario.system(fmu_dir)
    inputs = scenario.inputs(system.rover)
    n = system.n_wheels
    chassis_md = FmuFile(fmu_dir / "Chassis.fmu")
    wheel_md = FmuFile(fmu_dir / "WheelSuspension.fmu")
    cvr = {k: v.value_reference for k, v in chassis_md.variables.items()}
    wvr = {k: v.value_reference for k, v in wheel_md.variables.items()}
    chassis_md.close()
    wheel_md.close()

    def run() -> None:
        execution = CosimExecution.from_step_size(step_size=int(round(step * 1e9)))
        manipulator = CosimManipulator.create_override()
        execution.add_manipulator(manipulator=manipulator)
        c = execution.add_local_slave(CosimLocalSlave(fmu_path=str(fmu_dir / "Chassis.fmu"), instance_name="chassis"))
        wheels = [execution.add_local_slave(CosimLocalSlave(fmu_path=str(fmu_dir / "WheelSuspension.fmu"), instance_name=f"wheel{i}"))
                  for i in range(1, n + 1)]
        for name, value in system.contract_parameters("chassis").items():
            if name == "n_wheels":
                execution.integer_initial_value(c, cvr[name], int(value))
            else:
                execution.real_initial_value(c, cvr[name], float(value))
        torques, steers, _ = inputs.at(0.0)
        for i, w in enumerate(wheels, start=1):
            for name, value in system.contract_parameters(f"wheel{i}").items():
                execution.real_initial_value(w, wvr[name], float(value))
            execution.real_initial_value(w, wvr["torque"], torques[i - 1])
            execution.real_initial_value(w, wvr["steer"], steers[i - 1])
            links = [(c, cvr[f"wheel{i}.{h}"], w, wvr[h]) for h in ("hub_z", "hub_vz", "hub_vx", "hub_vy")]
            links += [(w, wvr[f], c, cvr[f"wheel{i}.{f}"]) for f in ("Fx", "Fy", "Fz")]
            for link in links:
                if execution.connect_real_variables(*link) != 0:
                    raise RuntimeError(f"libcosim refused the connection {link}")
        edges = [*inputs.breakpoints(0.0, scenario.duration), scenario.duration]
        for t in edges:
            execution.simulate_until(target_time=int(round(t * 1e9)))
            if t < scenario.duration:
                torques, steers, _ = inputs.at(t)
                for i, w in enumerate(wheels):
                    manipulator.slave_real_values(w, [wvr["torque"], wvr["steer"]], [torques[i], steers[i]])

    return run


NULL_UNIT = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class {name}(Fmi2Slave):
    """Does nothing, with the ports of the rover's {kind} unit."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for i in range({inputs}):
            setattr(self, f"u{{i}}", 0.0)
            self.register_variable(Real(f"u{{i}}", causality=Fmi2Causality.input))
        for i in range({outputs}):
            setattr(self, f"y{{i}}", 0.0)
            self.register_variable(Real(f"y{{i}}", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        return True
'''


def floor_runner(n: int, step: float, duration: float, work: Path, every: int):
    """The FMI calls our master makes per step, on do-nothing units of the same port counts."""
    from pythonfmu.builder import FmuBuilder

    from chassis_fmu.ports import PORTS as CHASSIS_PORTS
    from wheel_fmu.ports import PORTS as WHEEL_PORTS

    paths = {}
    for name, ports in (("NullChassis", CHASSIS_PORTS), ("NullWheel", WHEEL_PORTS)):
        source = work / f"{name}.py"
        n_in = sum(p.causality == "input" for p in ports)
        n_out = sum(p.causality == "output" for p in ports)
        work.mkdir(parents=True, exist_ok=True)
        source.write_text(textwrap.dedent(NULL_UNIT.format(name=name, kind=name[4:], inputs=n_in, outputs=n_out)))
        FmuBuilder.build_FMU(source, dest=work)
        paths[name] = work / f"{name}.fmu"

    def run() -> None:
        c_file = fmi.FmuFile(paths["NullChassis"])
        w_file = fmi.FmuFile(paths["NullWheel"])
        chassis = c_file.instantiate("chassis")
        wheels = [w_file.instantiate(f"wheel{i}") for i in range(1, n + 1)]
        for u in (chassis, *wheels):
            u.setup(0.0, duration)
            u.enter_initialization()
            u.exit_initialization()
        arr = fmi.vr_array
        val = fmi.real_array
        hub_vr, hub_v = arr(list(range(36, 36 + 4 * n))), val([0.0] * 4 * n)
        force_vr, force_v = arr(list(range(3 * n))), val([0.0] * 3 * n)
        extra_vr, extra_v = arr(list(range(84, 99))), val([0.0] * 15)
        in_vr, in_v = arr(list(range(7))), val([0.0] * 7)
        out3_vr, out3_v = arr(list(range(7, 10))), val([0.0] * 3)
        out_vr, out_v = arr(list(range(7, 25))), val([0.0] * 18)
        steps = int(round(duration / step))
        for k in range(steps + 1):
            t = k * step
            record = k % every == 0
            chassis.get_real(hub_vr, hub_v)
            for w in wheels:
                w.set_real(in_vr, in_v)
                w.get_real(out_vr, out_v) if record else w.get_real(out3_vr, out3_v)
            chassis.set_real(force_vr, force_v)
            if record:
                chassis.get_real(extra_vr, extra_v)
            if k == steps:
                break
            for w in wheels:
                w.set_real(in_vr, in_v)
                w.do_step(t, step)
                w.get_real(out3_vr, out3_v)
            chassis.set_real(force_vr, force_v)
            chassis.do_step(t, step)
        for u in (chassis, *wheels):
            u.terminate_and_free()
        c_file.close()
        w_file.close()

    return run


@dataclass
class Row:
    n_wheels: int
    step: float
    steps: int
    duration: float
    ours: float
    inside_share: float
    calls: int
    reference: float
    libcosim: float | None
    floor: float


def reference_runner(scenario):
    rover = scenario.rover()
    inputs = scenario.inputs(rover)
    return lambda: simulate_reference(
        rover, inputs, initial_speed=scenario.initial_speed, stop_time=scenario.duration, output_interval=scenario.output_interval
    )


def measure(n: int, args, fmu_dir: Path, work: Path) -> Row:
    scenario = load_scenario(SCENARIO, n_wheels=n)
    step = args.step or scenario.step_size
    steps = int(round(scenario.duration / step))
    every = int(round((scenario.output_interval or step) / step))
    run = ours(scenario, fmu_dir, step)
    wall = median_time(run, args.repeats)
    with CallTimer() as timer:
        t0 = time.perf_counter()
        run()
        instrumented = time.perf_counter() - t0
    reference = median_time(reference_runner(scenario), max(1, args.repeats // 2))
    lib = None
    if not args.no_libcosim:
        try:
            lib = median_time(libcosim_runner(scenario, fmu_dir, step), args.repeats)
        except ImportError as exc:
            print(f"libcosimpy not available ({exc}); pip install libcosimpy", file=sys.stderr)
    floor = median_time(floor_runner(n, step, scenario.duration, work, every), args.repeats)
    return Row(n, step, steps, scenario.duration, wall, timer.total / instrumented, timer.calls, reference, lib, floor)


def report(rows: list[Row], repeats: int) -> None:
    print(f"front steering, {rows[0].duration:g} s simulated, medians of {repeats} runs\n")
    print("| N | step [ms] | who | wall [s] | real-time factor | us per step |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        for who, seconds in (
            ("rover-cosim (our master, built FMUs)", r.ours),
            ("monolithic reference (Radau)", r.reference),
            ("libcosimpy, same FMUs and step", r.libcosim),
            ("floor: same FMI calls on do-nothing FMUs", r.floor),
        ):
            if seconds is not None:
                print(f"| {r.n_wheels} | {r.step * 1e3:g} | {who} | {seconds:.3f} | {r.duration / seconds:.1f} | {seconds / r.steps * 1e6:.0f} |")
    print()
    for r in rows:
        print(f"N = {r.n_wheels}: {r.calls / r.steps:.0f} FMI calls per step; time inside FMU calls {r.inside_share:.0%}, "
              f"in the master {1 - r.inside_share:.0%} (one instrumented run)")
        ratios = [f"ours vs reference: {r.reference / r.ours:.2f}x faster"]
        if r.libcosim:
            ratios.append(f"ours vs libcosimpy: {r.libcosim / r.ours:.2f}x faster")
        ratios.append(f"ours / floor: {r.ours / r.floor:.2f}")
        print("        " + "; ".join(ratios))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--wheels", type=int, nargs="+", default=[6, 8])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--step", type=float, default=None, help="communication step [s] (default: the scenario's)")
    parser.add_argument("--no-libcosim", action="store_true")
    args = parser.parse_args()
    fmu_dir = default_fmu_dir()
    if not fmus_up_to_date(fmu_dir):
        build_fmus(fmu_dir)
    with tempfile.TemporaryDirectory(prefix="rover_bench_") as tmp:
        rows = [measure(n, args, fmu_dir, Path(tmp) / f"null{n}") for n in args.wheels]
    report(rows, args.repeats)


if __name__ == "__main__":
    main()
