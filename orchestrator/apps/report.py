"""``rover-cosim report``: one self-contained HTML page per run, comparison, study and demo.

A page needs no network and no server: the figures are embedded as PNG data,
the interactive plots are Plotly's offline HTML with plotly.js inlined once,
and the only script of our own sorts and filters the study's case table. A
run folder that is unreadable, partial or failed still gives a page, which
says what is missing.
"""

from __future__ import annotations

import base64
import csv
import html
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..cosim.results import RunResult
from ..rover.figure_sets import FIGURE_POINTS
from ..rover.key_figures import GROUPS as FIGURE_GROUPS
from ..rover.key_figures import presentation

# figures of a run by group, in page order (file stems written by rover.figures.plot_run)
GROUPS = {
    "Trajectory": ("trajectory",),
    "Chassis motion": ("velocity", "acceleration", "pitch", "roll", "yaw"),
    "Terrain": ("terrain", "elevation", "drive_power", "terrain_z"),
    "Per-wheel signals": ("wheel_load", "sinkage", "Fx_wheel", "Fy_wheel", "slip", "slip_angle", "traction", "omega"),
    "Inputs": ("inputs",),
    "Step size": ("step_size",),
}
REPORT = "report.html"

_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1200px; color: #222; }
h1 { margin-bottom: 0.2em; } h2 { border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 1.6em; }
table { border-collapse: collapse; margin: 0.5em 0; } td, th { border: 1px solid #ddd; padding: 0.25em 0.6em; text-align: left; }
th { background: #f4f4f4; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
.status { display: inline-block; padding: 0.15em 0.6em; border-radius: 0.3em; color: white; font-weight: bold; }
.ok { background: #2a7a2a; } .failed, .missing { background: #b02a2a; } .running { background: #b07a2a; }
.warn { background: #fff4d6; border-left: 4px solid #e0a800; padding: 0.4em 0.8em; margin: 0.4em 0; }
figure { display: inline-block; margin: 0.4em; } figure img { max-width: 560px; border: 1px solid #eee; }
figcaption { font-size: 0.85em; color: #555; } .small { font-size: 0.85em; color: #555; }
.cards { display: flex; flex-wrap: wrap; gap: 1em; } .card { border: 1px solid #ddd; padding: 0.6em; width: 270px; }
.card img { width: 100%; } .group { min-width: 320px; } .group h3 { margin: 0.2em 0; font-size: 1em; }
#headline figure img { max-width: 580px; }
"""

# sorting and filtering of the study's case table (no charting: plots are Plotly's)
_TABLE_SCRIPT = """
function sortTable(th) {
  const table = th.closest('table'), body = table.tBodies[0], col = th.cellIndex;
  const up = th.dataset.order !== 'asc'; th.dataset.order = up ? 'asc' : 'desc';
  const rows = Array.from(body.rows);
  const key = r => { const t = r.cells[col].dataset.value ?? r.cells[col].textContent; const x = parseFloat(t); return isNaN(x) ? t : x; };
  rows.sort((a, b) => { const x = key(a), y = key(b); return (x > y ? 1 : x < y ? -1 : 0) * (up ? 1 : -1); });
  rows.forEach(r => body.appendChild(r));
}
function filterTable(input) {
  const needle = input.value.toLowerCase();
  for (const r of document.getElementById(input.dataset.table).tBodies[0].rows) {
    r.style.display = r.textContent.toLowerCase().includes(needle) ? '' : 'none';
  }
}
"""


def _e(value: Any) -> str:
    return html.escape(str(value))


def _number(value: Any) -> str:
    return f"{value:.6g}" if isinstance(value, (int, float)) and not isinstance(value, bool) else _e(value)


def _image(path: Path, caption: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<figure><img src="data:image/png;base64,{data}" alt="{_e(caption)}"><figcaption>{_e(caption)}</figcaption></figure>'


def _page(title: str, body: str, *, plotly: bool = False, script: str = "") -> str:
    head = [f"<meta charset='utf-8'><title>{_e(title)}</title><style>{_STYLE}</style>"]
    if plotly:
        from plotly.offline import get_plotlyjs

        head.append(f"<script>{get_plotlyjs()}</script>")
    if script:
        head.append(f"<script>{script}</script>")
    return f"<!DOCTYPE html>\n<html lang='en'><head>{''.join(head)}</head><body>{body}</body></html>\n"


def _write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    part = path.with_name(path.name + ".part")
    part.write_text(text, encoding="utf-8")
    part.replace(path)
    return path


def _read_summary(folder: Path, problems: list[str]) -> dict[str, Any]:
    file = folder / "summary.json"
    if not file.is_file():
        problems.append(f"no summary.json in {folder}")
        return {}
    try:
        return json.loads(file.read_text())
    except (ValueError, UnicodeDecodeError) as exc:
        problems.append(f"summary.json is not readable JSON ({exc})")
        return {}


def _read_results(folder: Path, problems: list[str]) -> RunResult | None:
    file = next((f for f in (folder / "results.csv", folder / "results.parquet") if f.is_file()), None)
    if file is None:
        problems.append("no results file (results.csv or results.parquet)")
        return None
    try:
        result = RunResult.from_file(file, max_points=FIGURE_POINTS)
    except Exception as exc:  # a partial or corrupt file still gets a page
        problems.append(f"{file.name} could not be read: {type(exc).__name__}: {exc}")
        return None
    if len(result.time) == 0:
        problems.append(f"{file.name} holds no samples")
        return None
    return result


def _interactive(result: RunResult) -> list[str]:
    """Plotly charts of the main signals: zoom a time range, toggle wheels in the legend."""
    import plotly.graph_objects as go
    from plotly.io import to_html

    names = result.names()
    charts = []

    def chart(fig, title: str, x: str, y: str) -> None:
        fig.update_layout(title=title, xaxis_title=x, yaxis_title=y, height=380, margin=dict(l=60, r=20, t=50, b=50))
        charts.append(to_html(fig, full_html=False, include_plotlyjs=False, config={"displaylogo": False}))

    if "chassis.X" in names and "chassis.Y" in names:
        fig = go.Figure(go.Scatter(x=result["chassis.X"], y=result["chassis.Y"], mode="lines", name="CoG"))
        fig.update_yaxes(scaleanchor="x")
        chart(fig, "Trajectory of the CoG", "X [m]", "Y [m]")
    speeds = [n for n in ("chassis.vx", "chassis.vy", "chassis.yaw_rate") if n in names]
    if speeds:
        fig = go.Figure([go.Scatter(x=result.time, y=result[n], mode="lines", name=n) for n in speeds])
        chart(fig, "Chassis speeds", "time [s]", "m/s, rad/s")
    for signal, unit in (("wheel_load", "N"), ("slip", "-"), ("torque", "N m")):
        wheels = sorted((n for n in names if n.startswith("wheel") and n.endswith(f".{signal}")), key=lambda n: int(n[5:].split(".")[0]))
        if wheels:
            fig = go.Figure([go.Scatter(x=result.time, y=result[n], mode="lines", name=n.split(".")[0]) for n in wheels])
            chart(fig, f"{signal} per wheel", "time [s]", unit)
    return charts


def _table(rows: Sequence[tuple[str, Any]], table_id: str = "") -> str:
    cells = "".join(f"<tr><th>{_e(k)}</th><td class='num' data-key='{_e(k)}' data-value='{_e(v)}'>{_number(v)}</td></tr>" for k, v in rows)
    return f"<table{f' id={table_id!r}' if table_id else ''}>{cells}</table>"


HEADLINE = ("trajectory", "terrain", "velocity")  # the figures a reader looks at first, when the run drew them


def run_report(folder: str | Path, out: str | Path | None = None, result: RunResult | None = None) -> Path:
    """Write the report page of a run folder (default ``FOLDER/report.html``); returns its path. ``result``:
    the folder's results as the run read them back (decimated to ``FIGURE_POINTS``), to spare reading them again.

    In reading order: the status and any warning, the trajectory and the headline figures, the key figures
    grouped with their units, the interactive charts, every other figure by group, and last what was run
    (settings, FMUs and their checksums, versions, the scenario as run)."""
    folder = Path(folder)
    problems: list[str] = []
    summary = _read_summary(folder, problems)
    static = summary.get("solver") == "static"  # a table, no time series
    if static:
        result = None
    elif result is None or len(result.time) == 0:
        result = _read_results(folder, problems)
    scenario = summary.get("scenario", {}) if isinstance(summary.get("scenario"), dict) else {}
    name = scenario.get("name") or folder.name
    status = summary.get("status", "missing")
    parts = [f"<h1>{_e(name)}</h1><p><span class='status {_e(status)}' id='status'>{_e(status)}</span> "
             f"<span class='small'>{_e(scenario.get('description', ''))}</span></p>"]
    if summary.get("reason"):
        parts.append(f"<div class='warn' id='reason'>The run stopped: {_e(summary['reason'])}</div>")
    for p in problems:
        parts.append(f"<div class='warn missing-part'>{_e(p)}</div>")
    skipped = summary.get("skipped_parameters") or {}
    for unit, params in skipped.items():
        parts.append(f"<div class='warn'>{_e(unit)}: its FMU lacks the contract parameters {_e(', '.join(params))} (not set)</div>")
    figures_dir = folder / "figures"
    headline = [figures_dir / f"{stem}.png" for stem in HEADLINE if (figures_dir / f"{stem}.png").is_file()]
    if headline:
        parts.append("<section id='headline'>" + "".join(_image(p, p.stem.replace("_", " ")) for p in headline) + "</section>")
    parts.append(_key_figures_section(summary))
    charts = _interactive(result) if result is not None else []
    if charts:
        parts.append("<h2>Interactive</h2>" + "".join(charts))
    if not static:
        parts += _figure_groups(figures_dir, skip={p.stem for p in headline})
        if summary.get("figures") == "key":
            parts.append("<p class='small' id='more-figures'>The figures a reader looks at first; <code>rover-cosim run --figures all</code>"
                         " also draws acceleration, pitch, roll, yaw, sinkage, the wheel forces, slip angle, traction, spin, the inputs"
                         " and the step size.</p>")
    parts += _what_was_run(summary, scenario, static)
    return _write(Path(out) if out else folder / REPORT, _page(f"{name}: run report", "".join(parts), plotly=bool(charts)))


def _key_figures_section(summary: dict[str, Any]) -> str:
    """The key figures by group, each with its unit and rounded to four significant digits (the exact
    SI value in the cell's ``data-value``); the static analysis' table instead for a static run."""
    if summary.get("table"):
        columns = list(summary["table"][0])
        rows = "".join("<tr>" + "".join(f"<td class='num'>{_number(r[c])}</td>" for c in columns) + "</tr>" for r in summary["table"])
        return "<h2>Static table</h2><table id='static'><tr>" + "".join(f"<th>{_e(c)}</th>" for c in columns) + f"</tr>{rows}</table>"
    figures = summary.get("key_figures") or {}
    if not figures:
        return "<h2>Key figures</h2><p class='warn missing-part'>no key figures</p>"
    groups: dict[str, list[str]] = {}
    for key, value in figures.items():
        group, label, unit, factor = presentation(key)
        shown = f"{value * factor:.4g}" if isinstance(value, (int, float)) and not isinstance(value, bool) else _e(value)
        groups.setdefault(group, []).append(f"<tr><th title='{_e(key)}'>{_e(label)} [{_e(unit)}]</th>"
                                            f"<td class='num' data-key='{_e(key)}' data-value='{_e(value)}'>{shown}</td></tr>")
    order = [*FIGURE_GROUPS, "Other"]
    tables = "".join(f"<div class='group'><h3>{_e(g)}</h3><table>{''.join(groups[g])}</table></div>" for g in order if g in groups)
    return f"<h2>Key figures</h2><div id='key-figures' class='cards'>{tables}</div>"


def _what_was_run(summary: dict[str, Any], scenario: dict[str, Any], static: bool) -> list[str]:
    """The settings, the FMUs with their checksums, the versions and the scenario as run."""
    parts = ["<h2>What was run</h2>"]
    keys = ("file", "kind", "static_wheels") if static else ("file", "kind", "n_wheels", "drive", "steering", "duration", "step_size",
                                                              "output_interval", "coupling", "extrapolation")
    run_rows = [(k, scenario.get(k)) for k in keys if scenario.get(k) is not None]
    run_rows += [(k, summary[k]) for k in ("ssp", "solver", "steps", "wall_time_s", "real_time_factor", "recorded_until")
                 if summary.get(k) is not None]
    parts.append(_table(run_rows, "run"))
    if summary.get("fmus"):
        rows = "".join(f"<tr><td>{_e(u)}</td><td>{_e(Path(f.get('path', '')).name)}</td><td><code>{_e(f.get('sha256', ''))}</code></td></tr>"
                       for u, f in summary["fmus"].items())
        parts.append(f"<table id='fmus'><tr><th>unit</th><th>FMU</th><th>sha256</th></tr>{rows}</table>")
    if summary.get("versions"):
        parts.append("<p class='small'>" + ", ".join(f"{_e(k)} {_e(v)}" for k, v in summary["versions"].items()) + "</p>")
    if scenario:
        parts.append(f"<details><summary>The scenario as run</summary><pre>{_e(json.dumps(scenario, indent=2))}</pre></details>")
    return parts


def _figure_groups(figures: Path, skip: set[str] = frozenset()) -> list[str]:
    if not figures.is_dir():
        return ["<div class='warn missing-part'>no figures/ folder</div>"]
    pngs = {p.stem: p for p in sorted(figures.glob("*.png")) if p.stem not in skip}
    parts, used = [], set()
    for group, stems in GROUPS.items():
        found = [pngs[s] for s in stems if s in pngs]
        if found:
            parts.append(f"<h2>{_e(group)}</h2>" + "".join(_image(p, p.stem.replace("_", " ")) for p in found))
            used |= {p.stem for p in found}
    rest = [p for s, p in pngs.items() if s not in used]
    if rest:
        parts.append("<h2>Other figures</h2>" + "".join(_image(p, p.stem.replace("_", " ")) for p in rest))
    return parts


def comparison_report(out_dir: str | Path, labels: Sequence[str], table: dict[str, list[Any]]) -> Path:
    """The page of a comparison: the side-by-side key figures and the overlay figures in ``out_dir``."""
    out_dir = Path(out_dir)
    head = "".join(f"<th>{_e(label)}</th>" for label in labels)
    rows = "".join(f"<tr><th>{_e(k)}</th>" + "".join(f"<td class='num'>{_number(v)}</td>" for v in values) + "</tr>" for k, values in table.items())
    body = f"<h1>Comparison</h1><h2>Key figures</h2><table id='key-figures'><tr><th></th>{head}</tr>{rows}</table>"
    body += "".join(_figure_groups(out_dir))
    return _write(out_dir / REPORT, _page("comparison", body))


def study_report(study_dir: str | Path, name: str, case_links: bool) -> Path:
    """The page of a study: its cases as a sortable, filterable table, its figures, links to case reports."""
    study_dir = Path(study_dir)
    problems: list[str] = []
    rows: list[dict[str, str]] = []
    table_file = study_dir / "study.csv"
    if table_file.is_file():
        with table_file.open(newline="") as f:
            rows = list(csv.DictReader(f))
    else:
        problems.append("no study.csv")
    columns = list(rows[0]) if rows else []
    head = "".join(f"<th onclick='sortTable(this)' title='sort'>{_e(c)}</th>" for c in columns)
    body_rows = []
    for row in rows:
        cells = []
        for c in columns:
            value = row[c]
            report = study_dir / "cases" / value / "run" / REPORT
            if c == "case" and case_links and report.is_file():
                cells.append(f"<td data-value='{_e(value)}'><a href='cases/{_e(value)}/run/{REPORT}'>{_e(value)}</a></td>")
            else:
                cells.append(f"<td data-value='{_e(value)}'>{_e(value)}</td>")
        body_rows.append("<tr>" + "".join(cells) + "</tr>")
    body = f"<h1>{_e(name)}</h1><p>{len(rows)} cases. Click a column to sort.</p>"
    body += "".join(f"<div class='warn missing-part'>{_e(p)}</div>" for p in problems)
    body += "<input placeholder='filter cases' data-table='cases' oninput='filterTable(this)'>"
    body += f"<table id='cases'><thead><tr>{head}</tr></thead><tbody>{''.join(body_rows)}</tbody></table>"
    body += "".join(_figure_groups(study_dir / "figures"))
    return _write(study_dir / REPORT, _page(f"{name}: study report", body, script=_TABLE_SCRIPT))


def demo_index(demo_dir: str | Path, runs: Sequence[tuple[str, str]]) -> Path:
    """``demo_dir/index.html``: every run of the demo (folder name, one line) with a thumbnail and its report."""
    demo_dir = Path(demo_dir)
    cards = []
    for folder, line in runs:
        thumb = next((p for p in (demo_dir / folder / "figures" / "trajectory.png", demo_dir / folder / "trajectory.png") if p.is_file()), None)
        image = _image(thumb, folder) if thumb else ""
        target = f"{folder}/{REPORT}" if (demo_dir / folder / REPORT).is_file() else f"{folder}/"
        cards.append(f"<div class='card'><a href='{_e(target)}'><b>{_e(folder)}</b>{image}</a><p class='small'>{_e(line)}</p></div>")
    return _write(demo_dir / "index.html", _page("rover-cosim demo", f"<h1>rover-cosim demo</h1><div class='cards'>{''.join(cards)}</div>"))
