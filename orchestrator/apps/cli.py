"""The ``rover-cosim`` command line."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import traceback
from collections.abc import Sequence
from pathlib import Path

from ..cosim import ConfigurationError, RunResult
from ..fmi import FmuError
from ..rover.figure_sets import FIGURE_CHOICES
from ..ssp import SspError
from .scenario import ScenarioError


def _static(args: argparse.Namespace) -> int:
    from ..rover.static import format_grade_table, format_static_table, grade_table, static_table
    from .scenario import load_scenario

    for n in args.wheels:
        if n < 4 or n % 2:
            return _usage_error(f"--wheels: expected even wheel counts >= 4, got {n}")
    for deg in args.grade or ():
        if not 0.0 <= deg < 45.0:
            return _usage_error(f"--grade: expected grades within 0..45 deg, got {deg:g}")
    if not 0.0 < args.slip_limit <= 1.0:
        return _usage_error(f"--slip-limit: expected a slip within (0, 1], got {args.slip_limit:g}")
    if (args.drivetrain or args.speed_kmh is not None) and not args.grade:
        return _usage_error("--drivetrain, --speed-kmh: the motors' limits are on climbs: give --grade")
    if args.speed_kmh is not None and not (math.isfinite(args.speed_kmh) and args.speed_kmh > 0.0):
        return _usage_error(f"--speed-kmh: expected a positive speed, got {args.speed_kmh:g}")
    drivetrain = None
    if args.drivetrain:
        spec = load_scenario(Path(args.drivetrain)).drivetrain_spec()
        if spec is None:
            return _usage_error(f"--drivetrain: {args.drivetrain} has no [drivetrain] section")
        drivetrain = (spec.motor, spec.battery)
    elif args.speed_kmh is not None:
        return _usage_error("--speed-kmh: the motor-limited gradeability needs --drivetrain SCENARIO")
    rows = static_table(tuple(args.wheels))
    if args.grade:
        grades = grade_table(args.wheels, args.grade, args.slip_limit, drivetrain=drivetrain,
                             speed=None if args.speed_kmh is None else args.speed_kmh / 3.6)
        for row, climb in zip(rows, grades):
            row.update(climb)
        text = format_static_table(rows) + "\n\n" + format_grade_table(grades)
    else:
        text = format_static_table(rows)
    print(json.dumps(rows, indent=2) if args.json else text)
    return 0


def _wheel_bench(args: argparse.Namespace) -> int:
    from .bench import format_rows, wheel_bench

    rows, summary = wheel_bench(args)
    if args.json:
        print(json.dumps(json.loads((Path(args.out) / "bench.json").read_text()), indent=1))
        return 0
    print(format_rows(rows))
    zero = summary["zero_drawbar_pull"]
    if zero is not None:
        print(f"zero drawbar pull at slip {zero['slip']:.4f}: torque {zero['torque']:.2f} N m, sinkage {zero['sinkage'] * 1e3:.2f} mm")
    print(f"bench.csv, bench.json, summary.json and figures/bench.png in {args.out}/")
    return 0


def _calibrate(args: argparse.Namespace) -> int:
    from .calibrate import calibrate, format_calibration

    calibration = calibrate(args)
    if args.json:
        print(json.dumps(calibration.summary(), indent=1))
        return 0
    print(format_calibration(calibration))
    print(f"calibration.json, soil.toml and figures/calibration.png in {args.out}/")
    return 0


def _usage_error(message: str) -> int:
    print(f"rover-cosim: {message}", file=sys.stderr)
    return 2


def _option_problems(args: argparse.Namespace) -> list[str]:
    """What is wrong with the numeric options of ``run`` / ``export-ssp``, found before anything starts."""
    problems = []
    for option in ("step", "tolerance", "checkpoint_every", "stop"):
        value = getattr(args, option, None)
        if value is not None and not (math.isfinite(value) and value > 0.0):
            problems.append(f"--{option.replace('_', '-')}: expected a positive number, got {value:g}")
    wheels = getattr(args, "wheels", None)
    if wheels is not None and (wheels < 4 or wheels % 2):
        problems.append(f"--wheels: expected an even wheel count >= 4, got {wheels}")
    return problems


def _is_ssp(path: str) -> bool:
    return path.endswith(".ssp") or (Path(path) / "SystemStructure.ssd").is_file()


def _run(args: argparse.Namespace) -> int:
    from .runner import print_summary, resume_run, run_scenario, run_ssp
    from .scenario import load_scenario, with_checkpoints

    problems = _option_problems(args)
    if problems:
        return _usage_error("; ".join(problems))
    if args.resume is not None:
        given = [f for f, v in (("a scenario", args.scenario), ("--wheels", args.wheels), ("--step", args.step), ("--slip-model", args.slip_model),
                                ("--soil-model", args.soil_model), ("--step-control", args.step_control), ("--tolerance", args.tolerance),
                                ("--reference", args.reference), ("--out", args.out), ("--checkpoint-every", args.checkpoint_every),
                                ("--stop", args.stop), ("--loops", args.loops)) if v not in (None, False)]
        if given:
            raise ValueError(f"--resume continues a run as it was started: drop {', '.join(given)}")
        outcome = resume_run(Path(args.resume), progress=not args.quiet, figures=args.figures)
        _report_run(args, Path(args.resume), outcome.result)
        print_summary(outcome)
        return _exit_code(outcome)
    if args.scenario is None:
        raise ValueError("give a scenario file or an SSP archive to run, or --resume RUN_DIR")
    if _is_ssp(args.scenario):
        if args.wheels is not None or args.reference or args.animate or args.slip_model or args.soil_model:
            raise ValueError(f"{args.scenario}: --wheels, --reference, --animate, --slip-model and --soil-model "
                             "apply to scenario files, not to an SSP archive")
        out = Path(args.out) if args.out else Path("runs") / Path(args.scenario).stem
        outcome = run_ssp(Path(args.scenario), out, stop_time=args.stop, step_size=args.step, progress=not args.quiet, figures=args.figures,
                          step_control=args.step_control, tolerance=args.tolerance, loops=args.loops or "auto")
        _report_run(args, out)
        print_summary(outcome)
        return _exit_code(outcome)
    if args.stop is not None:
        raise ValueError(f"{args.scenario}: --stop applies to SSP archives; a scenario's duration is its [run] duration")
    if args.loops is not None:
        raise ValueError(f"{args.scenario}: --loops applies to SSP archives (a rover has no algebraic loops)")
    scenario = load_scenario(args.scenario, n_wheels=args.wheels, step_size=args.step, slip_model=args.slip_model, soil_model=args.soil_model,
                             step_control=args.step_control, tolerance=args.tolerance)
    if args.checkpoint_every is not None:
        scenario = with_checkpoints(scenario, args.checkpoint_every)
    out = Path(args.out) if args.out else Path("runs") / (scenario.name + (f"_{args.wheels}w" if args.wheels else ""))
    try:
        outcome = run_scenario(scenario, out, reference=args.reference, progress=not args.quiet, force=args.force, animate=args.animate,
                               figures=args.figures)
    except (ConfigurationError, FmuError) as exc:
        problems = exc.problems if isinstance(exc, ConfigurationError) else [str(exc)]
        raise ConfigurationError([f"{args.scenario}: " + "; ".join(problems)]) from None
    _report_run(args, out, None if args.reference else outcome.result)  # a reference's result is not decimated
    print_summary(outcome)
    return _exit_code(outcome)


def _exit_code(outcome) -> int:
    from .runner import finished

    if finished(outcome.status):
        return 0
    return 130 if outcome.reason == "interrupted" else 1


def _report_run(args: argparse.Namespace, out: Path, result: RunResult | None = None) -> None:
    """``report.html`` of the run in ``out``, from ``result`` where the run read its file back (else read again)."""
    if not args.no_report:
        from .report import run_report

        run_report(out, result=result)


def _report(args: argparse.Namespace) -> int:
    from .report import run_report

    folder = Path(args.run)
    if not folder.is_dir():
        raise ValueError(f"{folder}: no such run folder")
    print(run_report(folder, Path(args.out) if args.out else None))
    return 0


def _compare(args: argparse.Namespace) -> int:
    from .compare import compare_runs

    print(compare_runs([Path(d) for d in args.runs], Path(args.out), report=not args.no_report))
    return 0


def _export_ssp(args: argparse.Namespace) -> int:
    from .export import export_ssp
    from .scenario import load_scenario

    problems = _option_problems(args)
    if problems:
        return _usage_error("; ".join(problems))
    scenario = load_scenario(args.scenario, n_wheels=args.wheels, step_size=args.step, slip_model=args.slip_model, soil_model=args.soil_model,
                             step_control=args.step_control, tolerance=args.tolerance)
    try:
        path = export_ssp(scenario, Path(args.out), force_law=not args.held_forces)
    except (ConfigurationError, FmuError) as exc:
        problems = exc.problems if isinstance(exc, ConfigurationError) else [str(exc)]
        raise ConfigurationError([f"{args.scenario}: " + "; ".join(problems)]) from None
    print(path)
    return 0


def _check(args: argparse.Namespace) -> int:
    from ..rover.spec import default_fmu_dir
    from ..tools.compliance import PASS, SKIP, WARN, as_json, check_fmu, format_checks
    from .runner import ensure_fmus

    paths = [Path(p) for p in args.fmus]
    if not paths:
        folder = default_fmu_dir()
        ensure_fmus(folder, log=lambda *_: None)
        paths = sorted(folder.glob("*.fmu"))
    results = {p: check_fmu(p) for p in paths}
    print(as_json(results) if args.json else "\n".join(format_checks(p, c) for p, c in results.items()))
    return 0 if all(c.status in (PASS, SKIP, WARN) for checks in results.values() for c in checks) else 1


def _host_env(args: argparse.Namespace) -> int:
    from ..tools.host import shell_exports

    print(shell_exports())
    return 0


def _host_run(args: argparse.Namespace) -> int:
    import subprocess

    from ..tools.host import host_environment

    command = args.command_line[1:] if args.command_line[:1] == ["--"] else args.command_line
    if not command:
        raise ValueError("host-run needs a command: rover-cosim host-run -- CMD [ARGS]")
    try:
        return subprocess.run(command, env=host_environment()).returncode
    except OSError as exc:  # not found, not executable: the shell's codes
        print(f"rover-cosim host-run: {command[0]}: {exc.strerror}", file=sys.stderr)
        return 127 if isinstance(exc, FileNotFoundError) else 126


def _sweep(args: argparse.Namespace) -> int:
    from .study import load_study, plot_study, run_study

    study = load_study(args.study)
    out = Path(args.out) if args.out else Path("runs") / study.name
    rows = run_study(study, out, scheduler=args.scheduler, workers=args.workers, progress=not args.quiet)
    plot_study(study, rows, out)
    if not args.no_report:
        from .report import study_report

        study_report(out, study.name, case_links=study.keep_runs)
    failed = [r for r in rows if r.get("status") != "ok"]
    print(f"{study.name}: {len(rows) - len(failed)} cases ok, {len(failed)} failed; {out / 'study.csv'}, figures in {out / 'figures'}/")
    for r in failed:
        print(f"  case {r['case']}: {r.get('error')}")
    return 1 if failed else 0


def _demo(args: argparse.Namespace) -> int:
    from .demo import run_demo

    out = Path(args.out)
    failed = run_demo(out, progress=not args.quiet, report=not args.no_report)
    print(f"demo results in {out}/" + (f"; failed: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


def _overrides(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--step", type=float, help="communication step [s], overriding the file's")
    parser.add_argument("--wheels", type=int, help="wheel count, overriding the file's; N-dependent defaults are re-derived")
    parser.add_argument("--slip-model", choices=("steady", "transient"),
                        help="every wheel's slip model, over the file's: steady (model §3, default) or transient (model §11)")
    parser.add_argument("--soil-model", choices=("thesis", "wong_reece"),
                        help="every wheel's soil model, over the file's: thesis (model §3, default) or wong_reece (model §10)")
    parser.add_argument("--step-control", choices=("adaptive", "fixed"),
                        help="error-controlled steps from --step on, or fixed steps of --step, over the file's [run] step_control"
                             " (default: adaptive where validated — open loop or a speed hold, on level ground or planes —, fixed elsewhere;"
                             " an SSP archive: as it was exported)")
    parser.add_argument("--tolerance", type=float, help="tolerance of the adaptive steps, over the file's [run] tolerance (default 0.002)")
    parser.add_argument("--loops", choices=("auto", "delay", "refuse"),
                        help="an SSP archive's algebraic loops: auto (default) breaks a loop through an output that declares no "
                             "dependencies with a one-step delay, named in a warning, and refuses declared ones; delay breaks "
                             "every loop so; refuse refuses every loop")


def _add_static(sub) -> None:
    static = sub.add_parser("static", help="static wheel load, sinkage, resistances and T_min per configuration (Table 5.4)")
    static.add_argument("--wheels", type=int, nargs="+", default=[4, 6, 8], help="wheel counts (even, >= 4)")
    static.add_argument("--grade", type=float, nargs="+", metavar="DEG",
                        help="steady straight climbs of these grades [deg]: T_grade, wheel loads, slips, and the gradeability (model §8)")
    static.add_argument("--slip-limit", type=float, default=1.0, help="slip limit of the gradeability (default 1, the soil's limit)")
    static.add_argument("--drivetrain", metavar="SCENARIO", help="the motors and the battery of this scenario file's [drivetrain], on"
                        " every wheel: each grade's top speed (top_speed_kmh) and, with --speed-kmh, the motor-limited gradeability")
    static.add_argument("--speed-kmh", type=float, help="speed of the motor-limited gradeability (gradeability_motor_deg) [km/h]")
    static.add_argument("--json", action="store_true", help="print JSON instead of a table")
    static.set_defaults(handler=_static)


def _add_wheel_bench(sub) -> None:
    bench = sub.add_parser("wheel-bench", help="one wheel-suspension FMU on a virtual soil bin: slip (or torque) and slip-angle sweeps")
    bench.add_argument("--model", default="thesis", help="wheel-soil model: thesis (model §3) or wong_reece (model §10, slip sinkage)")
    bench.add_argument("--load", type=float, help="vertical wheel load [N], from a few newtons (default: the 6-wheel rover's static load, 1242 N)")
    bench.add_argument("--slips", help="imposed slips within [-1, 1]: values and start:stop:step ranges separated by commas, "
                                       "e.g. 0,0.1,0.2:0.6:0.2 (default 0:0.9:0.05)")
    bench.add_argument("--torques", type=float, nargs="+", metavar="N.m", help="imposed torques: the wheel finds its steady slip")
    bench.add_argument("--slip-angles", type=float, nargs="+", metavar="DEG", help="slip angles [deg] (default 0)")
    bench.add_argument("--wheel-radius", type=float, help="wheel radius [m] (default 0.5)")
    bench.add_argument("--wheel-width", type=float, help="wheel width [m] (default 0.4)")
    bench.add_argument("--wheel-mass", type=float, help="the rig wheel's own mass m_u [kg] (default: 100, or a quarter of the load's mass)")
    bench.add_argument("--grouser-height", type=float, default=0.0, help="grouser height [m] (default 0: a smooth rim)")
    bench.add_argument("--grouser-count", type=int, default=0, help="number of grousers on the rim (with --grouser-height)")
    bench.add_argument("--gravity", type=float, help="gravity where the rig stands [m/s2] (default 1.62, the Moon; 9.81 for a soil bin on Earth)")
    bench.add_argument("--soil-preset", metavar="NAME", help="a soil of the project's table data/soils.csv (the simulants of the "
                                                             "validation data, each with its citation); --soil values go over it")
    bench.add_argument("--soil", nargs="+", metavar="KEY=VALUE", help="soil values with the scenario files' [soil] keys (SI; friction_angle_deg)")
    bench.add_argument("--slip-sinkage", default="none", help="none, or ding: the sinkage exponent n + n1 max(s, 0) (model §12; the soil's n1)")
    bench.add_argument("--speed", type=float, default=0.5, help="travel speed of the carriage [m/s] (default 0.5)")
    bench.add_argument("--fmu", help="a wheel-suspension FMU with the contract's port names (default: fmus/WheelSuspension.fmu)")
    bench.add_argument("--out", default="runs/wheel_bench", help="output folder (default: runs/wheel_bench)")
    bench.add_argument("--json", action="store_true", help="print the rows as JSON")
    bench.set_defaults(handler=_wheel_bench)


def _add_run(sub) -> None:
    run = sub.add_parser("run", help="run a scenario file or an SSP archive: results.csv, summary.json and figures/")
    run.add_argument("scenario", nargs="?", help="scenario TOML file (see scenarios/), or an SSP 1.0 archive (.ssp)")
    run.add_argument("--out", help="output folder (default: runs/<scenario name>)")
    _overrides(run)
    run.add_argument("--stop", type=float, help="stop time [s] of an SSP archive's run (default: its DefaultExperiment)")
    run.add_argument("--reference", action="store_true", help="solve the monolithic reference instead of co-simulating the FMUs")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument("--force", action="store_true", help="run even beyond 1e8 steps or more output than the disk has free")
    run.add_argument("--no-report", action="store_true", help="no report.html")
    run.add_argument("--figures", choices=FIGURE_CHOICES, default="key",
                     help="figures/ to draw: key (default: trajectory, velocity, wheel loads, slip and every figure of the run's"
                          " kind: terrain, steering, ride, drivetrain, suspension), all (also acceleration, pitch, roll, yaw,"
                          " sinkage, forces, slip angle, traction, spin, inputs, step size) or none (results and summary only)")
    run.add_argument("--checkpoint-every", type=float, metavar="SECONDS",
                     help="write RUN/checkpoint.pkl every SECONDS of simulated time ([run] checkpoint_interval), for --resume")
    run.add_argument("--resume", metavar="RUN_DIR", help="continue the killed run in RUN_DIR from its last checkpoint")
    run.add_argument("--animate", action="store_true",
                     help="also write figures/animation.mp4 of the rover on the terrain (ffmpeg; else animation.gif through Pillow)")
    run.set_defaults(handler=_run)


def _add_report(sub) -> None:
    report = sub.add_parser("report", help="write a run folder's report.html: one self-contained page (figures, key figures, interactive plots)")
    report.add_argument("run", help="run folder written by 'rover-cosim run'")
    report.add_argument("--out", help="HTML file to write (default: RUN/report.html)")
    report.set_defaults(handler=_report)


def _add_compare(sub) -> None:
    compare = sub.add_parser("compare", help="overlay runs and print their key figures side by side")
    compare.add_argument("runs", nargs="+", help="run folders written by 'rover-cosim run'")
    compare.add_argument("--out", default="runs/comparison", help="folder for the overlay figures (default: runs/comparison)")
    compare.add_argument("--no-report", action="store_true", help="no report.html")
    compare.set_defaults(handler=_compare)


def _add_export_ssp(sub) -> None:
    ssp = sub.add_parser("export-ssp", help="write the configured system, its parameters and inputs as an SSP 1.0 archive")
    ssp.add_argument("scenario", help="scenario TOML file")
    ssp.add_argument("--out", default="rover.ssp", help="archive to write (default: rover.ssp)")
    _overrides(ssp)
    ssp.add_argument("--held-forces", action="store_true",
                     help="connect the wheel forces themselves, not their law over a step (plain force/velocity power bonds, e.g. for ECCO)")
    ssp.set_defaults(handler=_export_ssp)


def _add_check(sub) -> None:
    check = sub.add_parser("check", help="compliance checks of FMUs (default: the FMUs in fmus/)")
    check.add_argument("fmus", nargs="*", help="FMU files")
    check.add_argument("--json", action="store_true", help="print JSON instead of tables")
    check.set_defaults(handler=_check)


def _add_host_commands(sub) -> None:
    host_env = sub.add_parser("host-env", help="print the environment a non-Python FMI host needs for these FMUs")
    host_env.set_defaults(handler=_host_env)
    host_run = sub.add_parser("host-run", help="run a command (a C FMI host) with libpython preloaded: host-run -- CMD [ARGS]")
    host_run.add_argument("command_line", nargs=argparse.REMAINDER)
    host_run.set_defaults(handler=_host_run)


def _add_sweep(sub) -> None:
    sweep = sub.add_parser("sweep", help="run a design study (grid and/or Monte Carlo over scenario keys) on Dask")
    sweep.add_argument("study", help="study TOML file (see scenarios/studies/)")
    sweep.add_argument("--out", help="study folder (default: runs/<study name>); cases already in its study.csv are skipped")
    sweep.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://host:8786); default: a local cluster")
    sweep.add_argument("--workers", type=int, help="workers of the local cluster (default: one per core)")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar")
    sweep.add_argument("--no-report", action="store_true", help="no report.html")
    sweep.set_defaults(handler=_sweep)


def _add_demo(sub) -> None:
    demo = sub.add_parser("demo", help="build the FMUs, run every thesis maneuver and a terrain, path, gradeability and ride demo")
    demo.add_argument("--out", default="runs/demo", help="output folder (default: runs/demo)")
    demo.add_argument("--quiet", action="store_true", help="no progress bars")
    demo.add_argument("--no-report", action="store_true", help="no report pages and no index.html")
    demo.set_defaults(handler=_demo)


def _add_calibrate(sub) -> None:
    calibrate = sub.add_parser("calibrate", help="fit soil parameters to measured single-wheel points (drawbar pull, torque, sinkage)")
    calibrate.add_argument("data", help="CSV file of measured points, with the columns of data/validation/single_wheel_experiments.csv")
    calibrate.add_argument("--model", default="thesis", help="wheel-soil model: thesis (model §3) or wong_reece (model §10)")
    calibrate.add_argument("--slip-sinkage", default="none", help="none, or ding: the sinkage exponent n + n1 max(s, 0) (model §12)")
    calibrate.add_argument("--fit", help="the parameters to fit, separated by commas: any of n, n1, k_c, k_phi, cohesion (c), "
                                         "friction_angle_deg (phi), shear_modulus (K), wong_reece_c1 (c1), wong_reece_c2 (c2) "
                                         "(default n,k_phi,friction_angle_deg,shear_modulus, and n1 with slip sinkage)")
    calibrate.add_argument("--soil", nargs="+", metavar="KEY=VALUE", help="soil values over every row's soil (the [soil] keys, SI)")
    calibrate.add_argument("--source", nargs="+", metavar="NAME", help="fit only the rows of these sources (the source column)")
    calibrate.add_argument("--out", default="runs/calibration", help="output folder (default: runs/calibration)")
    calibrate.add_argument("--json", action="store_true", help="print the fit as JSON")
    calibrate.set_defaults(handler=_calibrate)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rover-cosim", description="Modular FMI co-simulation of a pressurized lunar rover.")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = parser.add_subparsers(dest="command", required=True)
    _add_static(sub)
    _add_wheel_bench(sub)
    _add_run(sub)
    _add_report(sub)
    _add_compare(sub)
    _add_export_ssp(sub)
    _add_check(sub)
    _add_host_commands(sub)
    _add_sweep(sub)
    _add_demo(sub)
    _add_calibrate(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except (ScenarioError, SspError, ConfigurationError, FmuError, ValueError, RuntimeError) as exc:
        if args.debug:
            traceback.print_exc()
        message = str(exc) if not isinstance(exc, ConfigurationError) else "; ".join(exc.problems)
        print(f"rover-cosim {args.command}: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"rover-cosim {args.command}: interrupted", file=sys.stderr)
        return 130


def entry_point() -> None:
    """The console script: main(), then an exit that skips pythonfmu's teardown."""
    code = main()
    from .. import fmi

    if fmi.libraries_loaded():
        # pythonfmu's libraries can corrupt the heap while the interpreter shuts
        # down; everything is written and flushed, so leave without that teardown
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


if __name__ == "__main__":
    entry_point()
