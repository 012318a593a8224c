"""The documented Python: every ``python`` block of the README and the example notebook's code cells, run as written."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import matplotlib
import pytest

from .third_party.toy_units import build_toy_units

ROOT = Path(__file__).resolve().parent.parent


def _run_blocks(blocks: list[str], name: str) -> dict:
    namespace: dict = {"__name__": "__main__"}
    for i, block in enumerate(blocks):
        try:
            exec(compile(block, f"{name}[{i}]", "exec"), namespace)
        except Exception as exc:  # name the block that failed
            raise AssertionError(f"{name}, block {i} failed: {type(exc).__name__}: {exc}\n{block}") from exc
    return namespace


@pytest.fixture
def workspace(tmp_path, fmu_dir, monkeypatch):
    """A folder laid out as the repository's root: scenarios/, the FMUs, and the toy units the README's engine example uses."""
    (tmp_path / "scenarios").symlink_to(ROOT / "scenarios")
    if not (shutil.which("gcc") or shutil.which("cc")):
        pytest.skip("the README's engine example runs the toy C units, which need a C compiler (gcc or cc)")
    (tmp_path / "toy_build").mkdir()
    for fmu in build_toy_units(tmp_path / "toy_build"):
        shutil.copy(fmu, tmp_path / fmu.name)
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    monkeypatch.chdir(tmp_path)
    matplotlib.use("Agg")
    return tmp_path


@pytest.mark.slow
def test_the_readme_python_blocks_run(workspace, capsys):
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.DOTALL)
    assert len(blocks) >= 4, "the README's Python examples"
    namespace = _run_blocks(blocks, "README.md")
    out = capsys.readouterr().out
    assert namespace["scenario"].n_wheels == 8 and namespace["fast"].metadata["rejected_steps"] >= 0
    for folder in ("api_front_steer_8w", "api_front_steer_8w_reference", "api_soft_straight"):
        assert json.loads((workspace / "runs" / folder / "summary.json").read_text())["status"] == "ok", folder
    assert (workspace / "toy.csv").is_file() and "ok" in out


def test_the_example_notebook_runs(workspace, capsys, monkeypatch):
    notebook = json.loads((ROOT / "examples" / "rover_api.ipynb").read_text())
    cells = ["".join(c["source"]) for c in notebook["cells"] if c["cell_type"] == "code"]
    monkeypatch.setenv("ROVER_COSIM_EXAMPLE_OUT", str(workspace / "notebook_runs"))
    namespace = _run_blocks(cells, "rover_api.ipynb")
    assert namespace["run"].status == "ok" and namespace["soft"].status == "ok"
    assert namespace["gap"] < 0.05  # co-simulation and reference agree to centimetres on a 12 s turn
    soft = namespace["soft"]
    if "frame" in namespace:  # pandas installed
        assert list(namespace["frame"].index) == list(soft.time) and (namespace["frame"]["chassis.vx"] == soft["chassis.vx"]).all()
    assert sorted(p.name for p in (workspace / "notebook_runs").iterdir()) == [
        "front_steer", "front_steer_6w", "front_steer_8w", "front_steer_reference", "soft_straight"]
    import matplotlib.pyplot as plt

    plt.close("all")
