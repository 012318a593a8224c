"""``rover-cosim compare``: overlay runs and tabulate their key figures."""

from __future__ import annotations

import json
from pathlib import Path

from ..cosim.results import RunResult
from ..rover.figure_sets import FIGURE_POINTS, recorded_wheels
from ..rover.figures import plot_comparison


def results_file(folder: Path) -> Path | None:
    """The results of a run folder: results.csv or results.parquet."""
    return next((f for f in (folder / "results.csv", folder / "results.parquet") if f.is_file()), None)


def load_run(folder: Path) -> tuple[str, RunResult, int, dict]:
    summary_path = folder / "summary.json"
    results = results_file(folder)
    if not summary_path.is_file() or results is None:
        raise ValueError(f"{folder}: not a run folder (expected summary.json and results.csv or results.parquet)")
    summary = json.loads(summary_path.read_text())
    result = RunResult.from_file(results, max_points=FIGURE_POINTS)
    n = summary["scenario"].get("n_wheels") or recorded_wheels(result)
    label = f"{summary['scenario']['name']} ({n} wheels)"
    return label, result, int(n), summary


def compare_runs(folders: list[Path], out_dir: Path, *, report: bool = True) -> str:
    """Write overlay figures (and ``report.html``) into ``out_dir`` and return the key-figure table."""
    runs = [load_run(f) for f in folders]
    plot_comparison([(label, result, n) for label, result, n, _ in runs], out_dir)
    keys: list[str] = []
    for *_, summary in runs:
        keys += [k for k in summary.get("key_figures", {}) if k not in keys]
    width = max(len(label) for label, *_ in runs)
    width = max(width, 14)
    header = f"{'':<24}" + "".join(f"{label:>{width + 2}}" for label, *_ in runs)
    lines = [header]
    for key in keys:
        cells = "".join(f"{summary.get('key_figures', {}).get(key, float('nan')):>{width + 2}.6g}" for *_, summary in runs)
        lines.append(f"{key:<24}{cells}")
    if report:
        from .report import comparison_report

        table = {key: [summary.get("key_figures", {}).get(key, float("nan")) for *_, summary in runs] for key in keys}
        comparison_report(out_dir, [label for label, *_ in runs], table)
    lines.append(f"figures in {out_dir}/")
    return "\n".join(lines)
