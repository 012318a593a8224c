"""SSP archives: our export runs back to the same results, a third-party archive
around units we did not write runs, and malformed archives stop with one line."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

from orchestrator.apps.cli import main
from orchestrator.apps.export import export_ssp
from orchestrator.apps.scenario import load_scenario
from orchestrator.cosim import RunResult

from .runs import short_turn
from .third_party.toy_units import build_toy_units, exact_solution

TOY = {"m1": 1.0, "m2": 2.0, "k0": 20.0, "k": 50.0, "c": 2.0, "x1": 0.1}


@pytest.mark.slow
def test_our_export_runs_back_to_the_same_results(fmu_dir, tmp_path, monkeypatch):
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    scenario_file = tmp_path / "short_turn.toml"
    scenario_file.write_text(short_turn(2.0))
    scenario = load_scenario(scenario_file)
    assert scenario.step_control is not None  # an open-loop maneuver steps under error control by default
    ssp = export_ssp(scenario, tmp_path / "rover.ssp", fmu_dir=fmu_dir)
    # the archive carries the step control in our annotation (other tools see OSP's fixed step)
    assert main(["run", str(scenario_file), "--out", str(tmp_path / "scenario"), "--quiet"]) == 0
    assert main(["run", str(ssp), "--out", str(tmp_path / "ssp"), "--quiet"]) == 0
    a = (tmp_path / "scenario" / "results.csv").read_text()
    b = (tmp_path / "ssp" / "results.csv").read_text()
    assert a.splitlines()[0] == b.splitlines()[0]  # the same columns (with master.step_size)
    assert "master.step_size" in a.splitlines()[0]
    assert a == b  # and the same values, to the last digit
    summary = json.loads((tmp_path / "ssp" / "summary.json").read_text())
    assert summary["step_control"]["adaptive"]["tolerance"] == scenario.step_control.tolerance
    assert (tmp_path / "ssp" / "figures" / "trajectory.png").is_file()
    # and fixed steps where asked, on both sides
    assert main(["run", str(scenario_file), "--out", str(tmp_path / "scenario_fixed"), "--quiet", "--step-control", "fixed"]) == 0
    assert main(["run", str(ssp), "--out", str(tmp_path / "ssp_fixed"), "--quiet", "--step-control", "fixed"]) == 0
    assert (tmp_path / "scenario_fixed" / "results.csv").read_text() == (tmp_path / "ssp_fixed" / "results.csv").read_text()


@pytest.mark.slow
def test_a_terrain_and_speed_hold_export_runs_back_to_the_same_results(fmu_dir, tmp_path, monkeypatch):
    """The terrain unit, its String surface, the speed hold and the connections' own predictors travel in the archive."""
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    scenario_file = Path(__file__).resolve().parent.parent / "scenarios" / "step_obstacle.toml"
    scenario = load_scenario(scenario_file)
    ssp = export_ssp(scenario, tmp_path / "step.ssp", fmu_dir=fmu_dir)
    with zipfile.ZipFile(ssp) as z:
        assert "resources/Terrain.fmu" in z.namelist() and b'name="hold"' in z.read("SystemStructure.ssd")
    assert main(["run", str(scenario_file), "--out", str(tmp_path / "scenario"), "--quiet", "--step-control", "fixed"]) == 0
    assert main(["run", str(ssp), "--out", str(tmp_path / "ssp"), "--quiet"]) == 0
    assert (tmp_path / "scenario" / "results.csv").read_text() == (tmp_path / "ssp" / "results.csv").read_text()


def test_a_skid_steered_path_export_runs_back_to_the_same_results(fmu_dir, tmp_path, monkeypatch):
    """The path, the yaw-rate hold and the pose fed back to the driver travel in the archive."""
    monkeypatch.setenv("ROVER_COSIM_FMUS", str(fmu_dir))
    base = Path(__file__).resolve().parent.parent / "scenarios"
    text = (base / "turn_comparison.toml").read_text().replace('steering = "ackermann"', 'steering = "skid"')
    scenario_file = tmp_path / "skid_path.toml"
    scenario_file.write_text(text.replace("duration = 40.0", "duration = 3.0").replace("paths/", f"{base}/paths/"))
    ssp = export_ssp(load_scenario(scenario_file), tmp_path / "skid.ssp", fmu_dir=fmu_dir)
    # an SSP carries fixed steps (OSP's FixedStepAlgorithm): the scenario's first step
    assert main(["run", str(scenario_file), "--out", str(tmp_path / "scenario"), "--quiet", "--step-control", "fixed"]) == 0
    assert main(["run", str(ssp), "--out", str(tmp_path / "ssp"), "--quiet"]) == 0
    a = (tmp_path / "scenario" / "results.csv").read_text()
    assert "driver.cross_track_error" in a.splitlines()[0]
    assert a == (tmp_path / "ssp" / "results.csv").read_text()


def _ssd(components: str, connections: str, experiment: str = '<ssd:DefaultExperiment startTime="0" stopTime="2.0"/>') -> str:
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    version="1.0" name="two_masses">
  <ssd:System name="two_masses">
    <ssd:Elements>{components}</ssd:Elements>
    <ssd:Connections>{connections}</ssd:Connections>
  </ssd:System>
  {experiment}
</ssd:SystemStructureDescription>"""


_COMPONENTS = """
      <ssd:Component name="mass1" source="resources/Mass.fmu">
        <ssd:ParameterBindings><ssd:ParameterBinding source="resources/mass1.ssv"/></ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="mass2" source="resources/Mass.fmu">
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="m2"><ssv:Parameters>
            <ssv:Parameter name="m"><ssv:Real value="2.0"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="spring" source="resources/Coupling.fmu">
        <ssd:ParameterBindings><ssd:ParameterBinding source="resources/spring.ssv"/></ssd:ParameterBindings>
      </ssd:Component>"""


def _connection(a: str, b: str) -> str:
    (ea, ca), (eb, cb) = a.split("."), b.split(".")
    return f'<ssd:Connection startElement="{ea}" startConnector="{ca}" endElement="{eb}" endConnector="{cb}"/>'


_CONNECTIONS = "".join(_connection(a, b) for a, b in (
    ("mass1.x", "spring.x1"), ("mass1.v", "spring.v1"), ("mass2.x", "spring.x2"), ("mass2.v", "spring.v2"),
    ("spring.F1", "mass1.F"), ("spring.F2", "mass2.F")))


def _ssv(values: dict[str, float]) -> str:
    rows = "".join(f'<ssv:Parameter name="{k}"><ssv:Real value="{v!r}"/></ssv:Parameter>' for k, v in values.items())
    return ('<?xml version="1.0" encoding="UTF-8"?><ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
            f'version="1.0" name="set"><ssv:Parameters>{rows}</ssv:Parameters></ssv:ParameterSet>')


@pytest.fixture(scope="module")
def toy_fmus(tmp_path_factory):
    return build_toy_units(tmp_path_factory.mktemp("toy"))


def _archive(path: Path, toy_fmus, ssd: str, extra: dict[str, str] | None = None, skip: tuple[str, ...] = ()) -> Path:
    mass, coupling, _ = toy_fmus
    files = {"SystemStructure.ssd": ssd, "resources/mass1.ssv": _ssv({"m": 1.0, "k0": 20.0, "x0": 0.1}),
             "resources/spring.ssv": _ssv({"k": 50.0, "c": 2.0}), **(extra or {})}
    with zipfile.ZipFile(path, "w") as z:
        for name, text in files.items():
            if name not in skip:
                z.writestr(name, text)
        for fmu in (mass, coupling):
            if f"resources/{fmu.name}" not in skip:
                z.write(fmu, f"resources/{fmu.name}")
    return path


def test_a_third_party_ssp_runs(toy_fmus, tmp_path):
    ssp = _archive(tmp_path / "toy.ssp", toy_fmus, _ssd(_COMPONENTS, _CONNECTIONS))
    assert main(["run", str(ssp), "--step", "0.001", "--out", str(tmp_path / "out"), "--quiet"]) == 0
    result = RunResult.from_csv(tmp_path / "out" / "results.csv")
    assert {"mass1.x", "mass2.v", "spring.F1"} <= set(result.names())  # every output, as element.connector
    exact = np.array([exact_solution(t, **TOY) for t in result.time])
    assert result.time[-1] == pytest.approx(2.0)
    assert np.abs(result["mass1.x"] - exact[:, 0]).max() < 1e-4 and np.abs(result["mass2.x"] - exact[:, 2]).max() < 1e-4


def test_a_system_level_binding_overrides_the_component_level_one(toy_fmus, tmp_path):
    """SSP 1.0.1 §5: bindings at a higher level of the hierarchy take precedence over lower ones."""
    from orchestrator.ssp import read_ssp

    system_binding = """<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="top"><ssv:Parameters>
            <ssv:Parameter name="mass1.m"><ssv:Real value="3.0"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>"""
    ssd = _ssd(_COMPONENTS, _CONNECTIONS).replace("<ssd:Elements>", system_binding + "<ssd:Elements>", 1)
    with read_ssp(_archive(tmp_path / "top.ssp", toy_fmus, ssd)) as archive:
        units = {u.name: u for u in archive.system.units}
        assert units["mass1"].parameters["m"] == 3.0  # the system's, over mass1.ssv's 1.0
        assert units["mass1"].parameters["k0"] == 20.0  # the component's where the system says nothing
        assert archive.step_control is None and archive.algorithm == "gauss-seidel"  # no annotation of ours: fixed steps


def _run_archive(ssp: Path, out: Path) -> RunResult:
    assert main(["run", str(ssp), "--step", "0.001", "--out", str(out), "--quiet", "--no-report"]) == 0
    return RunResult.from_csv(out / "results.csv")


# mass1 at the top; system "pair" holds mass2 and system "link", which holds the spring. Every signal
# between mass1 and the spring passes through system connectors; one hop doubles and the next halves.
_NESTED = """
      <ssd:Component name="mass1" source="resources/Mass.fmu">
        <ssd:ParameterBindings><ssd:ParameterBinding source="resources/mass1.ssv"/></ssd:ParameterBindings>
      </ssd:Component>
      <ssd:System name="pair">
        <ssd:Connectors>
          <ssd:Connector name="x1" kind="input"/><ssd:Connector name="v1" kind="input"/><ssd:Connector name="F1" kind="output"/>
        </ssd:Connectors>
        <ssd:Elements>
          <ssd:Component name="mass2" source="resources/Mass.fmu"/>
          <ssd:System name="link">
            <ssd:Connectors>
              <ssd:Connector name="x1" kind="input"/><ssd:Connector name="v1" kind="input"/><ssd:Connector name="x2" kind="input"/>
              <ssd:Connector name="v2" kind="input"/><ssd:Connector name="F1" kind="output"/><ssd:Connector name="F2" kind="output"/>
            </ssd:Connectors>
            <ssd:Elements>
              <ssd:Component name="spring" source="resources/Coupling.fmu">
                <ssd:ParameterBindings><ssd:ParameterBinding source="resources/spring.ssv"/></ssd:ParameterBindings>
              </ssd:Component>
            </ssd:Elements>
            <ssd:Connections>
              <ssd:Connection startConnector="x1" endElement="spring" endConnector="x1" suppressUnitConversion="true">
                <ssc:LinearTransformation factor="500.0"/></ssd:Connection>
              <ssd:Connection startConnector="v1" endElement="spring" endConnector="v1"/>
              <ssd:Connection startConnector="x2" endElement="spring" endConnector="x2"/>
              <ssd:Connection startConnector="v2" endElement="spring" endConnector="v2"/>
              <ssd:Connection startElement="spring" startConnector="F1" endConnector="F1"/>
              <ssd:Connection startElement="spring" startConnector="F2" endConnector="F2"/>
            </ssd:Connections>
          </ssd:System>
        </ssd:Elements>
        <ssd:Connections>
          <ssd:Connection startConnector="x1" endElement="link" endConnector="x1" suppressUnitConversion="true">
            <ssc:LinearTransformation factor="2.0"/></ssd:Connection>
          <ssd:Connection startConnector="v1" endElement="link" endConnector="v1"/>
          <ssd:Connection startElement="mass2" startConnector="x" endElement="link" endConnector="x2"/>
          <ssd:Connection startElement="mass2" startConnector="v" endElement="link" endConnector="v2"/>
          <ssd:Connection startElement="link" startConnector="F1" endConnector="F1"/>
          <ssd:Connection startElement="link" startConnector="F2" endElement="mass2" endConnector="F"/>
        </ssd:Connections>
      </ssd:System>"""
_NESTED_CONNECTIONS = "".join(_connection(a, b) for a, b in (("mass1.x", "pair.x1"), ("mass1.v", "pair.v1"), ("pair.F1", "mass1.F")))
# the top level binds mass2's mass by its hierarchical name
_TOP_BINDING = """<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="top"><ssv:Parameters>
            <ssv:Parameter name="pair.mass2.m"><ssv:Real value="2.0"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>"""


def test_a_two_level_nested_system_runs_as_its_flat_equivalent(toy_fmus, tmp_path):
    flat = _run_archive(_archive(tmp_path / "flat.ssp", toy_fmus, _ssd(_COMPONENTS, _CONNECTIONS)), tmp_path / "flat")
    # x1 reaches the spring doubled, then multiplied by 500: m into the spring's mm, as unit conversion does in the flat system
    nested_ssd = _ssd(_NESTED, _NESTED_CONNECTIONS).replace("<ssd:Elements>", _TOP_BINDING + "<ssd:Elements>", 1)
    nested = _run_archive(_archive(tmp_path / "nested.ssp", toy_fmus, nested_ssd), tmp_path / "nested")
    names = {"mass1.x": "mass1.x", "mass2.x": "pair.mass2.x", "mass2.v": "pair.mass2.v", "spring.F1": "pair.link.spring.F1"}
    assert set(names.values()) <= set(nested.names())
    np.testing.assert_array_equal(nested.time, flat.time)
    for flat_name, nested_name in names.items():
        np.testing.assert_allclose(nested[nested_name], flat[flat_name], rtol=0, atol=1e-12, err_msg=nested_name)
    exact = np.array([exact_solution(t, **TOY) for t in nested.time])
    assert np.abs(nested["pair.mass2.x"] - exact[:, 2]).max() < 1e-4


def test_a_system_in_its_own_ssd_file_runs_as_the_same_system_inline(toy_fmus, tmp_path):
    nested_ssd = _ssd(_NESTED, _NESTED_CONNECTIONS).replace("<ssd:Elements>", _TOP_BINDING + "<ssd:Elements>", 1)
    inline = _run_archive(_archive(tmp_path / "inline.ssp", toy_fmus, nested_ssd), tmp_path / "inline")
    start, end = _NESTED.index('<ssd:System name="pair">'), _NESTED.rindex("</ssd:System>") + len("</ssd:System>")
    pair = _NESTED[start:end]
    pair_ssd = ('<?xml version="1.0" encoding="UTF-8"?><ssd:SystemStructureDescription '
                'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
                'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0" name="pair">' + pair +
                "</ssd:SystemStructureDescription>")
    top = _NESTED[:start] + '<ssd:Component name="pair" source="resources/pair.ssd" type="application/x-ssp-definition"/>' + _NESTED[end:]
    top_ssd = _ssd(top, _NESTED_CONNECTIONS).replace("<ssd:Elements>", _TOP_BINDING + "<ssd:Elements>", 1)
    _run_archive(_archive(tmp_path / "external.ssp", toy_fmus, top_ssd, {"resources/pair.ssd": pair_ssd}), tmp_path / "external")
    assert (tmp_path / "external" / "results.csv").read_text() == (tmp_path / "inline" / "results.csv").read_text()
    assert "pair.link.spring.F1" in inline.names()


def test_a_parameter_mapping_renames_and_transforms_as_its_mapped_equivalent(toy_fmus, tmp_path):
    _run_archive(_archive(tmp_path / "flat.ssp", toy_fmus, _ssd(_COMPONENTS, _CONNECTIONS)), tmp_path / "flat")
    mapping = ('<?xml version="1.0" encoding="UTF-8"?><ssm:ParameterMapping xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping" '
               'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0">'
               '<ssm:MappingEntry source="mass" target="m"/>'
               '<ssm:MappingEntry source="stiffness_kN_per_m" target="k0"><ssc:LinearTransformation factor="1000.0"/></ssm:MappingEntry>'
               '</ssm:ParameterMapping>')
    components = _COMPONENTS.replace('<ssd:ParameterBinding source="resources/mass1.ssv"/>',
                                     '<ssd:ParameterBinding source="resources/vendor.ssv"><ssd:ParameterMapping source="resources/vendor.ssm"/>'
                                     '</ssd:ParameterBinding>')
    extra = {"resources/vendor.ssv": _ssv({"mass": 1.0, "stiffness_kN_per_m": 0.02, "x0": 0.1}), "resources/vendor.ssm": mapping}
    mapped = _run_archive(_archive(tmp_path / "mapped.ssp", toy_fmus, _ssd(components, _CONNECTIONS), extra), tmp_path / "mapped")
    assert (tmp_path / "mapped" / "results.csv").read_text() == (tmp_path / "flat" / "results.csv").read_text()
    assert mapped["mass1.x"][0] == pytest.approx(0.1)


def test_an_unpacked_folder_may_take_its_fmus_from_beside_it(toy_fmus, tmp_path):
    from orchestrator.ssp import read_ssp

    mass, coupling, _ = toy_fmus
    folder = tmp_path / "project" / "system"
    (folder / "resources").mkdir(parents=True)
    (tmp_path / "project" / "fmus").mkdir()
    for fmu in (mass, coupling):
        (tmp_path / "project" / "fmus" / fmu.name).write_bytes(fmu.read_bytes())
    (folder / "SystemStructure.ssd").write_text(_ssd(_COMPONENTS, _CONNECTIONS).replace('source="resources/Mass.fmu"', 'source="../fmus/Mass.fmu"')
                                                .replace('source="resources/Coupling.fmu"', 'source="../fmus/Coupling.fmu"'))
    (folder / "resources" / "mass1.ssv").write_text(_ssv({"m": 1.0, "k0": 20.0, "x0": 0.1}))
    (folder / "resources" / "spring.ssv").write_text(_ssv({"k": 50.0, "c": 2.0}))
    with read_ssp(folder) as archive:
        assert {u.fmu.resolve() for u in archive.system.units} == {(tmp_path / "project" / "fmus" / f.name).resolve() for f in (mass, coupling)}
    flat = _run_archive(_archive(tmp_path / "flat.ssp", toy_fmus, _ssd(_COMPONENTS, _CONNECTIONS)), tmp_path / "flat")
    unpacked = _run_archive(folder, tmp_path / "unpacked")
    np.testing.assert_array_equal(unpacked["mass2.x"], flat["mass2.x"])


MALFORMED = {
    "missing resource": (dict(skip=("resources/Coupling.fmu",)), "SystemStructure.ssd: Component 'spring': source 'resources/Coupling.fmu' is missing"),
    "unknown variable": (dict(ssd=_ssd(_COMPONENTS, _CONNECTIONS + _connection("mass1.position", "spring.k"))),
                         "connection mass1.position -> spring.k: mass1 (Mass.fmu) has no variable 'position'"),
    "incompatible units": (dict(ssd=_ssd(_COMPONENTS, _CONNECTIONS.replace(_connection("spring.F2", "mass2.F"), _connection("mass1.v", "mass2.F")))),
                           "connection mass1.v -> mass2.F: unit 'm/s' of mass1.v is incompatible with 'N' of mass2.F"),
    "algebraic loop": ({}, "algebraic loop of direct-feedthrough outputs: "),
    "bad XML": (dict(ssd="<ssd:SystemStructureDescription"), "SystemStructure.ssd: not well-formed XML"),
    "escaping entry": (dict(extra={"../outside.txt": "x"}), "archive entry '../outside.txt' would be written outside the extraction folder"),
    "unknown component type": (dict(ssd=_ssd('<ssd:Component name="sub" source="resources/sub.txt" type="text/plain"/>', "")),
                               "Component 'sub': type 'text/plain' is not supported"),
    "missing system file": (dict(ssd=_ssd('<ssd:Component name="sub" source="resources/sub.ssd" type="application/x-ssp-definition"/>', "")),
                            "Component 'sub': source 'resources/sub.ssd' is missing from the archive"),
    "system connector": (dict(ssd=_ssd(_COMPONENTS, '<ssd:Connection startConnector="a" endElement="mass1" endConnector="F"/>')),
                         "connections to the system's own connectors are not supported"),
    "outside the archive": (dict(ssd=_ssd(_COMPONENTS.replace('source="resources/Mass.fmu"', 'source="../Mass.fmu"'), _CONNECTIONS)),
                            "source '../Mass.fmu' is not a path inside the archive"),
    "unknown mapping file": (dict(ssd=_ssd(_COMPONENTS.replace('<ssd:ParameterBinding source="resources/spring.ssv"/>',
                                                               '<ssd:ParameterBinding source="resources/spring.ssv">'
                                                               '<ssd:ParameterMapping source="resources/none.ssm"/></ssd:ParameterBinding>'),
                                           _CONNECTIONS)),
                             "ParameterMapping: source 'resources/none.ssm' is missing from the archive"),
}


@pytest.mark.parametrize("case", list(MALFORMED))
def test_a_malformed_ssp_stops_with_one_line(case, toy_fmus, tmp_path, capsys):
    kwargs, expected = MALFORMED[case]
    ssd = kwargs.pop("ssd", _ssd(_COMPONENTS, _CONNECTIONS))
    if case == "algebraic loop":  # two gains feeding each other
        ssd = _ssd('<ssd:Component name="a" source="resources/Gain.fmu"/><ssd:Component name="b" source="resources/Gain.fmu"/>',
                   _connection("a.y", "b.u") + _connection("b.y", "a.u"))
        path = tmp_path / "bad.ssp"
        with zipfile.ZipFile(path, "w") as z:
            z.writestr("SystemStructure.ssd", ssd)
            z.write(toy_fmus[2], "resources/Gain.fmu")
    else:
        path = _archive(tmp_path / "bad.ssp", toy_fmus, ssd, **kwargs)
    out = tmp_path / "out"
    assert main(["run", str(path), "--step", "0.01", "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(path) in err and expected in err, err
    assert not (out / "results.csv").exists()
    assert not (tmp_path / "outside.txt").exists()


def test_the_export_is_valid_against_the_ssp_1_0_schemas(fmu_dir, tmp_path):
    """The SSD and every SSV against the official SSP 1.0 XML schemas (as pyssp-standard ships
    them, a test extra); every unit a parameter names is defined in its SSV, and every set has
    the one name a master applying sets by name asks for."""
    pyssp = pytest.importorskip("pyssp_standard", reason="pyssp-standard (a test extra) carries the SSP 1.0 schemas; not installed")
    from lxml import etree

    resources = Path(pyssp.__file__).parent / "resources"
    schemas = {suffix: etree.XMLSchema(etree.parse(str(resources / name)))
               for suffix, name in ((".ssd", "SystemStructureDescription.xsd"), (".ssv", "SystemStructureParameterValues.xsd"))}
    scenario = load_scenario(Path(__file__).resolve().parent.parent / "scenarios" / "rough_ride.toml")
    ssp = export_ssp(scenario, tmp_path / "rough.ssp", fmu_dir=fmu_dir)
    with zipfile.ZipFile(ssp) as z:
        documents = {n: etree.fromstring(z.read(n)) for n in z.namelist() if n.endswith((".ssd", ".ssv"))}
    assert len(documents) >= 10  # the SSD, chassis, six wheels, driver, terrain, suspension
    for name, doc in documents.items():
        schema = schemas[Path(name).suffix]
        assert schema.validate(doc), f"{name}: {schema.error_log.last_error}"
        if name.endswith(".ssv"):
            assert doc.get("name") == "initial"
            used = {r.get("unit") for r in doc.iter() if r.get("unit")}
            defined = {u.get("name") for u in doc.iter("{http://ssp-standard.org/SSP1/SystemStructureCommon}Unit")}
            assert used <= defined, f"{name}: units used but not defined: {used - defined}"
