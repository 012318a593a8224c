"""Fuzzing the files the new features read: SSP archives, terrain descriptions, height maps and
study files. Whatever hypothesis writes into them, the command line or the reader either accepts
the input or stops with one line naming the file (exit code 2), never with a traceback, and writes
nothing outside the output folder; a corpus of malformed files through the command line besides."""

from __future__ import annotations

import contextlib
import io
import math
import re
import shutil
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from orchestrator.apps.cli import main
from orchestrator.apps.scenario import ScenarioError, scenario_from_data
from orchestrator.apps.study import dump_toml, load_study
from orchestrator.rover.terrain import HeightMapError, load_height_map

from .test_fuzz import values
from .test_ssp import _COMPONENTS, _CONNECTIONS, _archive, _ssd
from .third_party.toy_units import build_toy_units

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
FILE = Path("/fuzz/scenario.toml")
SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


@contextlib.contextmanager
def _private_tempdir():
    """A temporary folder of its own for everything the code under test extracts (other processes
    on the machine make theirs in /tmp); it must be empty again afterwards but for ``work``."""
    folder = Path(tempfile.mkdtemp(prefix="fuzz_tmp_"))
    old, tempfile.tempdir = tempfile.tempdir, str(folder)
    work = folder / "work"
    work.mkdir()
    try:
        yield work
        left = sorted(p.name for p in folder.iterdir() if p != work)
        assert not left, f"left behind in the temporary folder: {left}"
    finally:
        tempfile.tempdir = old
        shutil.rmtree(folder, ignore_errors=True)


def _only_out_written(folder: Path, before: set[str]) -> None:
    assert {p.name for p in folder.iterdir()} - before <= {"out"}, sorted(p.name for p in folder.iterdir())


def _one_line(capsys, code: int) -> None:
    err = capsys.readouterr().err
    if code == 2:
        assert err.count("\n") == 1 and err.startswith("rover-cosim "), err
    assert "Traceback" not in err, err


# --- SSP archives -------------------------------------------------------------

@pytest.fixture(scope="module")
def toy_ssp(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("toy_ssp")
    return _archive(folder / "toy.ssp", build_toy_units(folder), _ssd(_COMPONENTS, _CONNECTIONS))


def _ssd_text(archive: bytes) -> str:
    with zipfile.ZipFile(io.BytesIO(archive)) as z:
        return z.read("SystemStructure.ssd").decode()


def _with_ssd(archive: bytes, ssd: str) -> bytes:
    out = io.BytesIO()
    try:
        with zipfile.ZipFile(io.BytesIO(archive)) as src, zipfile.ZipFile(out, "w") as dst:
            for item in src.infolist():
                dst.writestr(item, ssd.encode("utf-8", "surrogatepass") if item.filename == "SystemStructure.ssd" else src.read(item))
    except (zipfile.BadZipFile, EOFError):  # an earlier byte mutation broke an entry
        return archive
    return out.getvalue()


xml_text = st.text(alphabet=st.sampled_from('abcxyz019._-/<>&"\' ' + "é\u0000"), max_size=12)
mutations = st.one_of(
    st.tuples(st.just("attribute"), st.integers(0, 10**6), xml_text),  # the value of one attribute
    st.tuples(st.just("cut"), st.integers(0, 10**6), st.integers(1, 400)),  # a slice of the SSD removed
    st.tuples(st.just("truncate"), st.integers(0, 10**6), st.just(0)),  # the SSD ends early
    st.tuples(st.just("bytes"), st.integers(0, 10**6), st.integers(0, 255)),  # one byte of the archive
)


def _mutate(archive: bytes, mutation) -> bytes:
    kind, where, what = mutation
    if kind == "bytes":
        data = bytearray(archive)
        data[where % len(data)] = what
        return bytes(data)
    try:
        ssd = _ssd_text(archive)
    except (zipfile.BadZipFile, KeyError, UnicodeDecodeError, EOFError):  # an earlier byte mutation broke the archive itself
        return archive
    if kind == "attribute":
        spans = [m.span(1) for m in re.finditer(r'="([^"]*)"', ssd)] or [(0, 0)]
        a, b = spans[where % len(spans)]
        ssd = ssd[:a] + what.replace('"', "&quot;" if where % 2 else '"') + ssd[b:]
    elif kind == "cut":
        a = where % max(1, len(ssd))
        ssd = ssd[:a] + ssd[a + what:]
    else:
        ssd = ssd[: where % max(1, len(ssd))]
    return _with_ssd(archive, ssd)


@settings(max_examples=100, **SETTINGS)
@given(st.lists(mutations, min_size=1, max_size=3))
def test_any_mutated_ssp_runs_or_stops_with_one_line(toy_ssp, capsys, mutation_list):
    archive = toy_ssp.read_bytes()
    for mutation in mutation_list:
        archive = _mutate(archive, mutation)
    with _private_tempdir() as folder:
        ssp = folder / "fuzzed.ssp"
        ssp.write_bytes(archive)
        before = {p.name for p in folder.iterdir()}
        code = main(["run", str(ssp), "--stop", "0.05", "--step", "0.01", "--out", str(folder / "out"), "--quiet", "--no-report"])
        assert code in (0, 1, 2)
        _one_line(capsys, code)
        if code == 2:
            assert not (folder / "out" / "results.csv").exists()
        _only_out_written(folder, before)


def _corpus_ssp(base: bytes, name: str) -> bytes:
    ssd = _ssd_text(base)
    edits = {
        "not a zip": None,
        "empty archive": "",
        "no SystemStructure.ssd": "drop",
        "component without source": ssd.replace(' source="resources/Coupling.fmu"', ""),
        "component source an absolute path": ssd.replace('source="resources/Coupling.fmu"', 'source="/etc/passwd"'),
        "component source a folder": ssd.replace('source="resources/Coupling.fmu"', 'source="resources"'),
        "parameter set file missing": ssd.replace("resources/spring.ssv", "resources/nowhere.ssv"),
        "stop time before the start": ssd.replace('stopTime="2.0"', 'stopTime="-1.0"'),
        "stop time not a number": ssd.replace('stopTime="2.0"', 'stopTime="soon"'),
        "connection to an unknown element": ssd.replace('endElement="mass1"', 'endElement="mass9"', 1),
        "two connections into one input": ssd.replace("</ssd:Connections>",
                                                      '<ssd:Connection startElement="mass2" startConnector="x" endElement="spring" '
                                                      'endConnector="x1"/></ssd:Connections>'),
        "parameter value not a number": ssd.replace('<ssv:Real value="2.0"/>', '<ssv:Real value="heavy"/>'),
        "duplicate component names": ssd.replace('name="mass2"', 'name="mass1"'),
        "wrong root element": ssd.replace("ssd:SystemStructureDescription", "ssd:Nothing"),
    }
    edit = edits[name]
    if edit is None:
        return b"this is not an SSP archive"
    if edit == "":
        out = io.BytesIO()
        zipfile.ZipFile(out, "w").close()
        return out.getvalue()
    if edit == "drop":
        out = io.BytesIO()
        with zipfile.ZipFile(io.BytesIO(base)) as src, zipfile.ZipFile(out, "w") as dst:
            for item in src.infolist():
                if item.filename != "SystemStructure.ssd":
                    dst.writestr(item, src.read(item))
        return out.getvalue()
    return _with_ssd(base, edit)


SSP_CORPUS = ["not a zip", "empty archive", "no SystemStructure.ssd", "component without source", "component source an absolute path",
              "component source a folder", "parameter set file missing", "stop time before the start", "stop time not a number",
              "connection to an unknown element", "two connections into one input", "parameter value not a number",
              "duplicate component names", "wrong root element"]


@pytest.mark.parametrize("name", SSP_CORPUS)
def test_a_malformed_ssp_of_the_corpus_stops_with_one_line(name, toy_ssp, tmp_path, capsys):
    with _private_tempdir() as folder:
        ssp = folder / "bad.ssp"
        ssp.write_bytes(_corpus_ssp(toy_ssp.read_bytes(), name))
        assert main(["run", str(ssp), "--step", "0.01", "--out", str(folder / "out"), "--quiet", "--no-report"]) == 2, name
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and str(ssp) in err, err
        assert not (folder / "out").exists()


# --- terrain descriptions -------------------------------------------------------

TERRAIN_KEYS = {
    "plane": ["grade_deg", "grade", "direction_deg", "origin"],
    "ramp": ["start", "length", "grade_deg", "direction_deg"],
    "step": ["position", "height", "direction_deg"],
    "bump": ["start", "length", "height", "direction_deg"],
    "crater": ["x", "y", "diameter", "depth_ratio", "rim_ratio"],
    "rock": ["x", "y", "diameter", "height"],
    "procedural": ["seed", "area", "crater_density", "crater_diameters", "rock_abundance", "rock_diameters"],
    "height_map": ["file", "spacing", "dx", "dy", "origin", "height_scale", "height_offset"],
    "soil": ["region", "cohesion", "n", "friction_angle_deg", "name"],
}
VALID = {"plane": {"grade_deg": 3.0}, "ramp": {"start": 5.0, "length": 10.0, "grade_deg": 5.0}, "step": {"position": 4.0, "height": 0.1},
         "bump": {"start": 3.0, "length": 1.0, "height": 0.1}, "crater": {"x": 8.0, "y": 0.0, "diameter": 3.0},
         "rock": {"x": 6.0, "y": 1.0, "diameter": 0.3}, "procedural": {"seed": 1, "area": [3.0, 20.0, -5.0, 5.0]},
         "height_map": {"file": "map.npy", "spacing": 1.0}, "soil": {"region": [0.0, 10.0, -5.0, 5.0], "cohesion": 200.0}}


@settings(max_examples=300, **SETTINGS)
@given(st.lists(st.tuples(st.sampled_from(sorted(TERRAIN_KEYS)), st.integers(0, 9), values, st.booleans()), min_size=1, max_size=4))
def test_any_value_in_a_terrain_description_is_a_terrain_or_one_error_line(edits):
    terrain: dict = {}
    for kind, k, value, start_valid in edits:
        entries = terrain.setdefault(kind, [dict(VALID[kind]) if start_valid else {}])
        if isinstance(entries, list) and entries and isinstance(entries[0], dict):
            keys = TERRAIN_KEYS[kind]
            entries[0][keys[k % len(keys)]] = value
        if k == 9:
            terrain[kind] = value  # the section itself replaced by any value
    data = {"vehicle": {"wheels": 6}, "run": {"duration": 1.0}, "terrain": terrain}
    folder = Path(tempfile.mkdtemp(prefix="fuzz_terrain_"))
    np.save(folder / "map.npy", np.zeros((4, 5)))
    try:
        scenario = scenario_from_data(data, folder / "scenario.toml")
    except ScenarioError as exc:
        assert "\n" not in str(exc) and str(exc).startswith(str(folder / "scenario.toml")), str(exc)
        return
    if scenario.terrain is not None:
        for x, y in ((0.0, 0.0), (7.5, 0.5), (-30.0, 12.0), (1e4, -1e4)):
            assert math.isfinite(scenario.terrain.height(x, y))
    scenario.system()


# --- height maps ------------------------------------------------------------------

def _png(array: np.ndarray, mode: str) -> bytes:
    from PIL import Image

    out = io.BytesIO()
    Image.fromarray(array.astype({"I;16": np.uint16, "L": np.uint8, "RGB": np.uint8, "I": np.int32}[mode])
                    if mode != "RGB" else np.stack([array.astype(np.uint8)] * 3, axis=-1)).save(out, format="PNG")
    return out.getvalue()


grids = st.tuples(st.integers(0, 6), st.integers(0, 6)).flatmap(
    lambda shape: st.lists(st.floats(allow_nan=True, allow_infinity=True, width=32), min_size=shape[0] * shape[1],
                           max_size=shape[0] * shape[1]).map(lambda v: np.array(v, dtype=float).reshape(shape)))
height_map_files = st.one_of(
    st.tuples(st.sampled_from([".npy", ".csv", ".png"]), st.binary(max_size=300)),
    st.tuples(st.just(".csv"), st.text(alphabet=st.sampled_from("0123456789.,-e \nnaif"), max_size=80).map(str.encode)),
    st.tuples(st.just(".npy"), grids.map(lambda g: _npy(g))),
    st.tuples(st.just(".npy"), st.sampled_from([np.array([1, 2, 3]), np.array([[1 + 2j, 3], [4, 5]]), np.array([["a", "b"], ["c", "d"]]),
                                                np.zeros((2, 2, 2)), np.array([[True, False], [False, True]])]).map(lambda a: _npy(a))),
    st.tuples(st.just(".png"), st.tuples(grids.map(lambda g: np.nan_to_num(np.abs(g), posinf=255.0) % 255),
                                         st.sampled_from(["I;16", "L", "RGB"])).map(lambda a: _png(*a) if a[0].size else b"")),
)


def _npy(array: np.ndarray) -> bytes:
    out = io.BytesIO()
    np.save(out, array)
    return out.getvalue()


@settings(max_examples=300, **SETTINGS)
@given(height_map_files, st.sampled_from([1.0, 1e308, -2.0, 0.001]))
def test_any_height_map_file_is_a_height_map_or_one_error_line(file, scale):
    suffix, content = file
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"map{suffix}"
        path.write_bytes(content)
        try:
            hm = load_height_map(path, dx=1.0, dy=2.0, height_scale=scale)
        except HeightMapError as exc:
            assert "\n" not in str(exc) and str(exc).startswith(str(path)), str(exc)
            return
        assert np.isfinite(np.array(hm.heights)).all()
        assert math.isfinite(hm.height(0.5, 0.7))


# --- study files ------------------------------------------------------------------

STUDY_KEYS = ["name", "description", "base", "keep_runs", "grid", "monte_carlo", "figures", "cases"]
GRID_KEYS = ["vehicle.wheels", "vehicle.steering", "soil.cohesion", "inputs.torque.values", "run.step", "wheel.rear-left.radial_stiffness",
             "suspension.law", "terrain.crater", "nothing.here", "run"]
study_values = st.one_of(values, st.lists(values, min_size=1, max_size=3))


@settings(max_examples=150, **SETTINGS)
@given(st.dictionaries(st.sampled_from(STUDY_KEYS), values, max_size=3),
       st.dictionaries(st.sampled_from(GRID_KEYS), study_values, max_size=3),
       st.one_of(st.none(), st.dictionaries(st.sampled_from(["draws", "seed", "uniform", "normal", "extra"]), values, max_size=3)))
def test_any_study_file_is_a_study_or_one_error_line(top, grid, monte_carlo):
    data = {"name": "fuzz", "base": str(SCENARIOS / "front_steer.toml"), **top}
    if grid:
        data["grid"] = grid
    if monte_carlo is not None:
        data["monte_carlo"] = monte_carlo
    try:
        text = dump_toml(data)
    except TypeError:
        assume(False)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "study.toml"
        path.write_text(text)
        try:
            study = load_study(path)
        except ScenarioError as exc:
            assert "\n" not in str(exc) and str(exc).startswith(str(path)), str(exc)
            return
        assert study.cases


STUDY_CORPUS = [
    ("not TOML", "name = \n"),
    ("base missing", 'name = "x"\n'),
    ("base a number", "base = 3\n"),
    ("base file missing", 'base = "nowhere.toml"\n'),
    ("unknown top key", 'base = "{base}"\nworkers = 4\n'),
    ("grid a list", 'base = "{base}"\ngrid = [1, 2]\n'),
    ("grid values empty", 'base = "{base}"\n[grid]\n"vehicle.wheels" = []\n'),
    ("grid value refused", 'base = "{base}"\n[grid]\n"vehicle.wheels" = [6, 7]\n'),
    ("grid through a value", 'base = "{base}"\n[grid]\n"run.step.size" = [0.005]\n'),
    ("monte carlo draws zero", 'base = "{base}"\n[monte_carlo]\ndraws = 0\n[monte_carlo.uniform]\n"soil.cohesion" = [100.0, 200.0]\n'),
    ("monte carlo bounds reversed", 'base = "{base}"\n[monte_carlo]\ndraws = 3\n[monte_carlo.uniform]\n"soil.cohesion" = [200.0, 100.0]\n'),
    ("monte carlo negative deviation", 'base = "{base}"\n[monte_carlo]\ndraws = 3\n[monte_carlo.normal]\n"soil.cohesion" = [170.0, -3.0]\n'),
    ("keep_runs a string", 'base = "{base}"\nkeep_runs = "yes"\n'),
]


@pytest.mark.parametrize("label, text", STUDY_CORPUS, ids=[c[0] for c in STUDY_CORPUS])
def test_a_malformed_study_of_the_corpus_stops_with_one_line(label, text, tmp_path, capsys):
    f = tmp_path / "study.toml"
    f.write_text(text.replace("{base}", str(SCENARIOS / "front_steer.toml")))
    assert main(["sweep", str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 2, label
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(f) in err, err
    assert not (tmp_path / "out").exists()


TERRAIN_CORPUS = [
    ("terrain a number", "terrain = 3\n", "terrain"),
    ("unknown terrain kind", "[[terrain.volcano]]\nx = 1.0\n", "terrain.volcano"),
    ("crater without a diameter", "[[terrain.crater]]\nx = 1.0\ny = 0.0\n", "terrain.crater[0].diameter"),
    ("crater depth ratio 0.9", "[[terrain.crater]]\nx = 1.0\ny = 0.0\ndiameter = 2.0\ndepth_ratio = 0.9\n", "terrain.crater[0].depth_ratio"),
    ("rock higher than twice its diameter", "[[terrain.rock]]\nx = 1.0\ny = 0.0\ndiameter = 0.2\nheight = 1.0\n", "terrain.rock[0].height"),
    ("ramp of zero length", "[[terrain.ramp]]\nstart = 1.0\nlength = 0.0\ngrade_deg = 5.0\n", "terrain.ramp[0].length"),
    ("procedural without a seed", "[[terrain.procedural]]\narea = [0.0, 10.0, -5.0, 5.0]\n", "terrain.procedural[0].seed"),
    ("procedural area of three numbers", "[[terrain.procedural]]\nseed = 1\narea = [0.0, 10.0, 5.0]\n", "terrain.procedural[0].area"),
    ("height map a folder", '[[terrain.height_map]]\nfile = "."\nspacing = 1.0\n', "terrain.height_map[0].file"),
    ("height map of text", '[[terrain.height_map]]\nfile = "words.csv"\nspacing = 1.0\n', "terrain.height_map[0].file"),
    ("height map 8-bit PNG", '[[terrain.height_map]]\nfile = "rgb.png"\nspacing = 1.0\nheight_scale = 0.01\n', "16-bit"),
    ("soil region inverted", "[[terrain.soil]]\nregion = [10.0, 0.0, -5.0, 5.0]\ncohesion = 100.0\n", "terrain.soil[0].region"),
]


@pytest.mark.parametrize("label, section, expected", TERRAIN_CORPUS, ids=[c[0] for c in TERRAIN_CORPUS])
def test_a_malformed_terrain_of_the_corpus_stops_with_one_line(label, section, expected, tmp_path, capsys):
    from PIL import Image

    (tmp_path / "words.csv").write_text("high,low\nlow,high\n")
    Image.fromarray(np.zeros((4, 4, 3), dtype=np.uint8)).save(tmp_path / "rgb.png")
    f = tmp_path / "bad.toml"
    f.write_text("[vehicle]\nwheels = 6\n[run]\nduration = 1.0\n" + section)
    assert main(["run", str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 2, label
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(f) in err and expected in err, err
    assert not (tmp_path / "out").exists()
