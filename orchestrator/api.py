"""The rover in Python: load or build a scenario, override any key, run it, read the results.

::

    from orchestrator import api

    scenario = api.load("scenarios/front_steer.toml", wheels=8, overrides={"soil.cohesion": 250.0})
    run = api.run(scenario, out="runs/my_turn")
    run["chassis.yaw_rate"]          # a NumPy array, one value per recorded time (run.time)
    run.key_figures["distance"]      # the key figures of summary.json
    run.dataframe()                  # every signal as a pandas DataFrame (where pandas is installed)

A scenario is the same object the command line runs: every key is checked
as in a scenario file (an override is a key of the file, written with dots:
``"wheel.2.natural_frequency"``, ``"run.duration"``), and a run writes the
same folder (``results.csv``, ``summary.json``, ``figures/``). ``reference=True``
solves the monolithic reference instead of co-simulating the FMUs.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .apps.runner import RunOutcome, run_scenario
from .apps.scenario import apply_overrides, read_toml, scenario_from_data, with_models
from .cosim import RunResult
from .rover.scenario import Scenario, ScenarioError

__all__ = ["Run", "Scenario", "ScenarioError", "from_dict", "load", "run"]


def load(path: str | Path, *, overrides: Mapping[str, Any] | None = None, wheels: int | None = None, step: float | None = None,
         slip_model: str | None = None, soil_model: str | None = None, step_control: str | None = None,
         tolerance: float | None = None) -> Scenario:
    """The scenario file at ``path`` with ``overrides`` (file keys, dotted or nested) and the command line's overrides
    (``wheels`` re-derives every wheel-count-dependent default, as ``--wheels`` does); :class:`ScenarioError` names
    the file and the key of anything wrong."""
    file = Path(path)
    return from_dict(read_toml(file), file=file, overrides=overrides, wheels=wheels, step=step, slip_model=slip_model,
                     soil_model=soil_model, step_control=step_control, tolerance=tolerance)


def from_dict(data: Mapping[str, Any], *, file: str | Path = "<scenario>", overrides: Mapping[str, Any] | None = None,
              wheels: int | None = None, step: float | None = None, slip_model: str | None = None, soil_model: str | None = None,
              step_control: str | None = None, tolerance: float | None = None) -> Scenario:
    """A scenario built in code from the tables a scenario file holds (``{"vehicle": {"wheels": 6}, "run": {...}}``),
    checked as a file is; ``file`` names it in errors and anchors relative FMU and path files."""
    file = Path(file)
    data = apply_overrides(data, overrides or {}, file)
    scenario = scenario_from_data(data, file, n_wheels=wheels, step_size=step, step_control=step_control, tolerance=tolerance)
    return with_models(scenario, slip_model=slip_model, soil_model=soil_model)


def run(scenario: Scenario, out: str | Path | None = None, *, reference: bool = False, figures: str | bool = "key",
        progress: bool = False, report: bool = False, fmu_dir: str | Path | None = None) -> Run:
    """Run ``scenario`` into the folder ``out`` (default ``runs/<name>``): co-simulated, or its monolithic
    ``reference``; ``figures`` the PNG figures drawn, as ``rover-cosim run --figures``: "key", "all" or "none"
    (True and False: "all" and "none"); ``report`` writes ``report.html``. A failed run returns
    too, with ``status == "failed"``, its ``reason`` and every sample up to the failure."""
    folder = Path(out) if out is not None else Path("runs") / scenario.name
    if isinstance(figures, bool):
        figures = "all" if figures else "none"
    outcome = run_scenario(scenario, folder, reference=reference, fmu_dir=None if fmu_dir is None else Path(fmu_dir),
                           progress=progress, figures=figures, log=lambda *_: None)
    if report:
        from .apps.report import run_report

        run_report(folder)
    return Run(outcome)


@dataclass
class Run:
    """A finished run: its folder, status, key figures and every recorded signal (read from its results file)."""

    outcome: RunOutcome

    def __post_init__(self) -> None:
        self._result: RunResult | None = None

    @property
    def out_dir(self) -> Path:
        return self.outcome.out_dir

    @property
    def status(self) -> str:
        """``"ok"`` or ``"failed"``."""
        return self.outcome.status

    @property
    def reason(self) -> str | None:
        return self.outcome.reason

    @property
    def summary(self) -> dict[str, Any]:
        """``summary.json``: the scenario as run, versions, steps, wall time, the key figures."""
        return self.outcome.summary

    @property
    def key_figures(self) -> dict[str, float]:
        return dict(self.summary.get("key_figures") or {})

    @property
    def result(self) -> RunResult:
        """Every recorded sample, at full resolution (read once from the results file)."""
        if self._result is None:
            files = [self.out_dir / f"results.{kind}" for kind in ("csv", "parquet")]
            present = [f for f in files if f.is_file()]
            if not present:
                raise FileNotFoundError(f"{self.out_dir}: no results file (a static scenario records a table: see summary['table'])")
            self._result = RunResult.from_file(present[0])
        return self._result

    @property
    def time(self) -> np.ndarray:
        """The recorded times [s]."""
        return self.result.time

    @property
    def signals(self) -> list[str]:
        """The recorded signals' names (``chassis.X``, ``wheel1.sinkage``, ...; SI units)."""
        return self.result.names()

    def __getitem__(self, name: str) -> np.ndarray:
        return self.result[name]

    def dataframe(self):
        """Every signal as a pandas DataFrame indexed by time [s]; ImportError saying so where pandas is not installed."""
        try:
            import pandas
        except ImportError:
            raise ImportError("Run.dataframe() needs pandas: pip install pandas (or use run[name] and run.time)") from None
        result = self.result
        return pandas.DataFrame(result.signals, index=pandas.Index(result.time, name="time"))

    @property
    def figures(self) -> list[Path]:
        """The figures drawn (PNG files), by name."""
        return sorted((self.out_dir / "figures").glob("*.png"))
