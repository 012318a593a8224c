"""``rover-cosim sweep``: design studies (grids and Monte Carlo) run on Dask.

A study file names a base scenario and the axes to vary, each a dotted key
path of the scenario file (``vehicle.wheels``, ``soil.cohesion``,
``inputs.torque.values``, ``wheel.rear-left.radial_stiffness`` ...):

```toml
name = "thesis_comparison"
base = "../front_steer.toml"           # relative to this file
keep_runs = false                      # per-case run folders (results.csv, figures)

[set]                                  # keys set in every case
"run.duration" = 20.0

[grid]                                 # every combination of the listed values
"vehicle.wheels" = [4, 6, 8]
"vehicle.steering" = ["front", "double"]

[monte_carlo]                          # draws, crossed with the grid
draws = 50
seed = 1
[monte_carlo.uniform]                  # key = [low, high]
"soil.friction_angle_deg" = [30.0, 40.0]
[monte_carlo.normal]                   # key = [mean, standard deviation]
"soil.cohesion" = [170.0, 30.0]
```

Each case is an independent co-simulation of the FMUs in a Dask worker
process (an embedded local cluster, one worker per core, unless a scheduler
address is given). ``study.csv`` gets one row per case; a study folder that
already holds rows skips those cases (resumable), and a failing case is
recorded with its error while the others complete. Every case's scenario is
written as ``cases/<id>/scenario.toml``, which ``rover-cosim run`` reproduces
bit for bit.
"""

from __future__ import annotations

import csv
import hashlib
import itertools
import json
import math
import random
import tempfile
import time as wallclock
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..rover.key_figures import FIGURE_NAMES, PER_WHEEL_FIGURES, is_key_figure
from .scenario import ScenarioError, read_toml, scenario_from_data

KEY_FIGURES = ("distance_travelled", "final_heading_deg", "peak_yaw_rate_deg_s", "min_wheel_load", "max_wheel_load", "peak_sinkage",
               "peak_slip", "motor_energy", "energy_per_metre", "final_vx", "final_drive_torque", "turning_radius")
_TOP_KEYS = {"name", "description", "base", "keep_runs", "set", "grid", "monte_carlo", "figures"}


@dataclass
class Study:
    file: Path
    name: str
    description: str
    base_file: Path
    base: dict[str, Any]
    axes: list[str]
    cases: list[dict[str, Any]]  # axis key -> value, one dict per case
    keep_runs: bool = False
    meta: dict[str, Any] = field(default_factory=dict)
    figures: tuple[str, ...] = KEY_FIGURES  # the key figures tabulated and plotted


def _set(data: dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    node = data
    for part in parts[:-1]:
        child = node.setdefault(part, {})
        if not isinstance(child, dict):
            raise KeyError(key)
        node = child
    node[parts[-1]] = value


def _absolute_files(data: dict[str, Any], anchor: Path) -> None:
    """Make the files a scenario names (units' FMUs, height maps, a path) absolute, so the case
    file runs from anywhere."""

    def absolute(name: str) -> str:
        path = Path(name)
        return str(path if path.is_absolute() else (anchor / path).resolve())

    for unit in data.get("units", {}).values():
        if isinstance(unit, dict) and isinstance(unit.get("fmu"), str) and unit["fmu"] != "default":
            unit["fmu"] = absolute(unit["fmu"])
    maps = data.get("terrain", {}).get("height_map", []) if isinstance(data.get("terrain"), dict) else []
    for entry in [maps] if isinstance(maps, dict) else maps:
        if isinstance(entry, dict) and isinstance(entry.get("file"), str):
            entry["file"] = absolute(entry["file"])
    path = data.get("inputs", {}).get("path") if isinstance(data.get("inputs"), dict) else None
    if isinstance(path, dict) and isinstance(path.get("file"), str):
        path["file"] = absolute(path["file"])


def case_id(values: Mapping[str, Any]) -> str:
    return hashlib.sha256(json.dumps(values, sort_keys=True, default=str).encode()).hexdigest()[:12]


def case_data(study: Study, values: Mapping[str, Any]) -> dict[str, Any]:
    """The base scenario with this case's values set (a fresh copy)."""
    data = json.loads(json.dumps(study.base))
    for key, value in values.items():
        if key != "draw":  # the Monte Carlo draw number names the case, it sets nothing
            _set(data, key, value)
    _absolute_files(data, study.base_file.parent)
    data["name"] = f"{study.name}_{case_id(values)}"
    return data


def load_study(path: str | Path) -> Study:
    """Read and check a study file, and every case's scenario against the scenario rules."""
    file = Path(path)
    data = read_toml(file)
    unknown = sorted(set(data) - _TOP_KEYS)
    if unknown:
        raise ScenarioError(file, unknown[0], f"unknown key (known here: {', '.join(sorted(_TOP_KEYS))})")
    base_ref = data.get("base")
    if not isinstance(base_ref, str):
        raise ScenarioError(file, "base", "missing; expected the path of the base scenario file")
    base_file = (file.parent / base_ref).resolve()
    if not base_file.is_file():
        raise ScenarioError(file, "base", f"no such scenario file {base_file}")
    base = read_toml(base_file)
    settings = data.get("set", {})
    if not isinstance(settings, dict):
        raise ScenarioError(file, "set", "expected a table of key = value, set in every case")
    for key, value in settings.items():
        try:
            _set(base, key, value)
        except KeyError:
            raise ScenarioError(file, f"set.{key}", "passes through a value of the base scenario that is not a table") from None
    keep_runs = data.get("keep_runs", False)
    if not isinstance(keep_runs, bool):
        raise ScenarioError(file, "keep_runs", f"expected true or false, got {keep_runs!r}")
    grid = data.get("grid", {})
    if not isinstance(grid, dict):
        raise ScenarioError(file, "grid", "expected a table of key = [values]")
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ScenarioError(file, f"grid.{key}", f"expected a non-empty list of values, got {values!r}")
    points = [dict(zip(grid, combo)) for combo in itertools.product(*grid.values())] if grid else [{}]
    axes = list(grid)
    mc = data.get("monte_carlo")
    draws: list[dict[str, Any]] = [{}]
    mc_axes: list[str] = []
    if mc is not None:
        draws, mc_axes = _draws(file, mc)
        axes += mc_axes
    cases = []
    for point in points:
        for k, draw in enumerate(draws):
            values = {**point, **draw}
            if mc is not None:
                values["draw"] = k
            cases.append(values)
    if mc is not None:
        axes.append("draw")
    study = Study(file, str(data.get("name", file.stem)), str(data.get("description", "")), base_file, base, axes, cases, keep_runs,
                  figures=_figures(file, data.get("figures", list(KEY_FIGURES))))
    study.meta["monte_carlo_axes"] = mc_axes if mc is not None else []
    for values in cases:  # every case must be a valid scenario before anything runs
        try:
            scenario_from_data(case_data(study, values), base_file)
        except KeyError as exc:
            raise ScenarioError(file, f"key {exc.args[0]}", "passes through a value of the base scenario that is not a table") from None
        except ScenarioError as exc:
            raise ScenarioError(file, f"case {json.dumps(values)}", f"{exc.key}: {exc.expected}") from None
    return study


def _figures(file: Path, names: Any) -> tuple[str, ...]:
    """The study's ``figures``: names of :class:`~orchestrator.rover.key_figures.KeyFigures`."""
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise ScenarioError(file, "figures", f"expected a non-empty list of key figure names, got {names!r}")
    for i, name in enumerate(names):
        if not is_key_figure(name):
            raise ScenarioError(file, f"figures[{i}]", f"expected a key figure ({', '.join(FIGURE_NAMES)}, or a per-wheel"
                                f" {', '.join(n + '<i>' for n in PER_WHEEL_FIGURES)}), got {name!r}")
    return tuple(names)


def _draws(file: Path, mc: Any) -> tuple[list[dict[str, Any]], list[str]]:
    if not isinstance(mc, dict):
        raise ScenarioError(file, "monte_carlo", "expected a table")
    unknown = sorted(set(mc) - {"draws", "seed", "uniform", "normal"})
    if unknown:
        raise ScenarioError(file, f"monte_carlo.{unknown[0]}", "unknown key (known here: draws, seed, uniform, normal)")
    n = mc.get("draws")
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise ScenarioError(file, "monte_carlo.draws", f"expected a positive integer, got {n!r}")
    seed = mc.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool):
        raise ScenarioError(file, "monte_carlo.seed", f"expected an integer, got {seed!r}")
    specs = []
    for kind in ("uniform", "normal"):
        table = mc.get(kind, {})
        if not isinstance(table, dict):
            raise ScenarioError(file, f"monte_carlo.{kind}", f"expected a table of key = [two numbers], got {table!r}")
        for key, params in table.items():
            ok = isinstance(params, list) and len(params) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in params)
            if not ok or not all(math.isfinite(v) for v in params):
                raise ScenarioError(file, f"monte_carlo.{kind}.{key}", f"expected [two finite numbers], got {params!r}")
            if kind == "uniform" and params[0] > params[1]:
                raise ScenarioError(file, f"monte_carlo.uniform.{key}", f"expected [low, high] with low <= high, got {params}")
            if kind == "normal" and params[1] < 0:
                raise ScenarioError(file, f"monte_carlo.normal.{key}", f"expected a standard deviation >= 0, got {params[1]}")
            specs.append((kind, key, float(params[0]), float(params[1])))
    if not specs:
        raise ScenarioError(file, "monte_carlo", "no distribution given (monte_carlo.uniform or monte_carlo.normal)")
    rng = random.Random(seed)
    draws = []
    for _ in range(n):
        draws.append({key: (rng.uniform(a, b) if kind == "uniform" else rng.gauss(a, b)) for kind, key, a, b in specs})
    return draws, [key for _, key, _, _ in specs]


def dump_toml(data: Mapping[str, Any]) -> str:
    """TOML text of a scenario document (tables, arrays of tables, scalars, lists)."""
    lines: list[str] = []

    def scalar(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(v) if not (isinstance(v, float) and not math.isfinite(v)) else ("nan" if math.isnan(v) else ("inf" if v > 0 else "-inf"))
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(scalar(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{json.dumps(k)} = {scalar(x)}" for k, x in v.items()) + " }"
        raise TypeError(f"cannot write {v!r} as TOML")

    def table(prefix: list[str], node: Mapping[str, Any]) -> None:
        def nested(v: Any) -> bool:
            return isinstance(v, dict) or (isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v))

        simple = {k: v for k, v in node.items() if not nested(v)}
        if prefix and simple:
            lines.append(f"[{'.'.join(json.dumps(p) for p in prefix)}]")
        for k, v in simple.items():
            lines.append(f"{json.dumps(k)} = {scalar(v)}")
        for k, v in node.items():
            if isinstance(v, dict):
                table([*prefix, k], v)
            elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
                for item in v:
                    lines.append(f"[[{'.'.join(json.dumps(p) for p in [*prefix, k])}]]")
                    for ik, iv in item.items():
                        lines.append(f"{json.dumps(ik)} = {scalar(iv)}")

    table([], data)
    return "\n".join(lines) + "\n"


def run_case(study_dir: str, case: dict[str, Any], data: dict[str, Any], keep_runs: bool, fmu_dir: str,
             key_figures: tuple[str, ...] = KEY_FIGURES) -> dict[str, Any]:
    """One case, in a worker: writes its scenario file, runs it, returns its row."""
    from .runner import run_scenario
    from .scenario import load_scenario

    cid = case_id(case)
    row: dict[str, Any] = {"case": cid, **{k: json.dumps(v) if isinstance(v, (list, dict)) else v for k, v in case.items()}}
    folder = Path(study_dir) / "cases" / cid
    folder.mkdir(parents=True, exist_ok=True)
    scenario_file = folder / "scenario.toml"
    scenario_file.write_text(dump_toml(data))
    t0 = wallclock.perf_counter()
    try:
        scenario = load_scenario(scenario_file)
        with tempfile.TemporaryDirectory(prefix="rover_case_") as tmp:
            out = folder / "run" if keep_runs else Path(tmp)
            outcome = run_scenario(scenario, out, fmu_dir=Path(fmu_dir), progress=False, figures="key" if keep_runs else "none",
                                   log=lambda *_: None)
            if keep_runs:
                from .report import run_report

                run_report(out)
        row["status"] = outcome.status
        row["error"] = outcome.reason or ""
        row["motion"] = outcome.summary.get("motion") or ""
        figures = outcome.summary.get("key_figures", {})
    except Exception as exc:  # a failing case is recorded, the others go on
        row["status"] = "failed"
        row["error"] = f"{type(exc).__name__}: {exc}"
        row["motion"] = ""
        figures = {}
    row["wall_time_s"] = wallclock.perf_counter() - t0
    row.update({k: figures.get(k, math.nan) for k in key_figures})
    return row


def _read_done(path: Path) -> dict[str, dict[str, str]]:
    if not path.is_file():
        return {}
    with path.open(newline="") as f:
        return {row["case"]: row for row in csv.DictReader(f)}


def run_study(study: Study, out_dir: str | Path, *, scheduler: str | None = None, workers: int | None = None, fmu_dir: Path | None = None,
              progress: bool = True, log=print) -> list[dict[str, Any]]:
    """Run every case not already in ``out_dir/study.csv``; returns all rows, old and new."""
    from dask.distributed import Client, LocalCluster, as_completed

    from ..rover.spec import default_fmu_dir
    from .runner import ensure_fmus

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    fmu_dir = Path(fmu_dir or default_fmu_dir()).resolve()
    ensure_fmus(fmu_dir, log)
    table = out / "study.csv"
    done = _read_done(table)
    todo = [c for c in study.cases if done.get(case_id(c), {}).get("status") != "ok"]
    columns = ["case", *study.axes, "status", "error", "motion", "wall_time_s", *study.figures]
    rows = [r for r in done.values() if r.get("status") == "ok"]
    log(f"{study.name}: {len(study.cases)} cases, {len(study.cases) - len(todo)} already done, {len(todo)} to run")
    if todo:
        cluster = None
        if scheduler is None:
            import os

            cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(scheduler or cluster)
        try:
            futures = [
                client.submit(run_case, str(out.resolve()), case, case_data(study, case), study.keep_runs, str(fmu_dir), study.figures,
                              pure=False)
                for case in todo
            ]
            bar = None
            if progress:
                from tqdm import tqdm

                bar = tqdm(total=len(futures), unit="case", delay=1.0)
            with _Writer(table, columns, rewrite=rows) as writer:
                for future in as_completed(futures):
                    row = future.result()
                    rows.append(row)
                    writer.write(row)
                    if bar is not None:
                        bar.update(1)
            if bar is not None:
                bar.close()
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    return rows


class _Writer:
    """study.csv, rewritten with the rows kept and appended row by row (each flushed)."""

    def __init__(self, path: Path, columns: list[str], rewrite: list[dict[str, Any]]) -> None:
        self.path, self.columns, self.rewrite = path, columns, rewrite

    def __enter__(self) -> _Writer:
        self.file = self.path.open("w", newline="")
        self.writer = csv.DictWriter(self.file, fieldnames=self.columns, extrasaction="ignore")
        self.writer.writeheader()
        for row in self.rewrite:
            self.writer.writerow(row)
        self.file.flush()
        return self

    def write(self, row: dict[str, Any]) -> None:
        self.writer.writerow(row)
        self.file.flush()

    def __exit__(self, *exc) -> None:
        self.file.close()


def plot_study(study: Study, rows: list[dict[str, Any]], out_dir: str | Path) -> list[Path]:
    """Each key figure against each axis (ok cases), one PNG per key figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir) / "figures"
    out.mkdir(parents=True, exist_ok=True)
    ok = [r for r in rows if r.get("status") == "ok"]
    axes = [a for a in study.axes if a != "draw"] or ["case"]
    written = [p for p in (plot_configurations(study, rows, out_dir),) if p is not None]
    for figure in study.figures:
        fig, panels = plt.subplots(1, len(axes), figsize=(5 * len(axes), 4), squeeze=False)
        for ax, axis in zip(panels[0], axes):
            xs = [str(r.get(axis)) for r in ok]
            ys = [float(r.get(figure, math.nan)) for r in ok]
            numeric = all(_is_number(x) for x in xs)
            if numeric:
                ax.plot([float(x) for x in xs], ys, "o", alpha=0.7)
            else:
                labels = sorted(set(xs))
                ax.plot([labels.index(x) for x in xs], ys, "o", alpha=0.7)
                ax.set_xticks(range(len(labels)), labels)
            ax.set_xlabel(axis)
            ax.set_ylabel(figure)
            ax.grid(True, alpha=0.3)
        fig.suptitle(f"{study.name}: {figure}")
        fig.tight_layout()
        path = out / f"{figure}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    return written


def plot_configurations(study: Study, rows: list[dict[str, Any]], out_dir: str | Path) -> Path | None:
    """Configurations side by side: for a grid, each key figure as grouped bars,
    one group per value of the first axis, one bar per combination of the others
    (mean over Monte Carlo draws)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grid_axes = [a for a in study.axes if a != "draw" and a not in _mc_axes(study)]
    ok = [r for r in rows if r.get("status") == "ok"]
    if not grid_axes or not ok:
        return None
    first, rest = grid_axes[0], grid_axes[1:]
    groups = sorted({str(r[first]) for r in ok}, key=_sort_key)
    series = sorted({tuple(str(r[a]) for a in rest) for r in ok}, key=lambda t: tuple(_sort_key(x) for x in t))
    rows_of_panels = -(-len(study.figures) // 4)
    fig, panels = plt.subplots(rows_of_panels, 4, figsize=(18, 4 * rows_of_panels), squeeze=False)
    for ax in panels.flat[len(study.figures):]:
        ax.set_visible(False)
    width = 0.8 / max(len(series), 1)
    for ax, figure in zip(panels.flat, study.figures):
        for k, combo in enumerate(series):
            means = []
            for g in groups:
                values = [float(r[figure]) for r in ok if str(r[first]) == g and tuple(str(r[a]) for a in rest) == combo]
                means.append(sum(values) / len(values) if values else math.nan)
            label = ", ".join(f"{a}={v}" for a, v in zip(rest, combo)) or None
            ax.bar([i + k * width for i in range(len(groups))], means, width, label=label)
        ax.set_xticks([i + width * (len(series) - 1) / 2 for i in range(len(groups))], groups)
        ax.set_xlabel(first)
        ax.set_title(figure)
        ax.grid(True, axis="y", alpha=0.3)
    if rest:
        panels.flat[0].legend(fontsize="small")
    fig.suptitle(f"{study.name}: configurations side by side")
    fig.tight_layout()
    path = Path(out_dir) / "figures" / "configurations.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _mc_axes(study: Study) -> set[str]:
    return set(study.meta.get("monte_carlo_axes", ()))


def _sort_key(text: str):
    return (0, float(text), "") if _is_number(text) else (1, 0.0, text)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
