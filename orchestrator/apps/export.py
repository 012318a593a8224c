"""``rover-cosim export-ssp``: the configured system as an SSP 1.0 archive.

The archive holds ``SystemStructure.ssd`` (one component per unit, their
connectors with units, every connection, a parameter binding per component,
the default experiment with the step as an Open Simulation Platform
annotation), one ``.ssv`` parameter set per component and the FMUs under
``resources/``. The maneuver's inputs travel with it: a driver-schedule
component (``DriverSchedule.fmu``, built by ``build-fmus``) whose per-wheel
torque and steering outputs are wired to the wheel units and whose schedule is
a string parameter. A tool that knows nothing of scenario files reproduces the
maneuver from the archive alone.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from driver_fmu.schedule import encode_schedules
from fmu_common.ports import BASE_UNITS

from .master import BoundPort, BoundUnit, prepare
from .scenario import Scenario, ScenarioError
from .system import CHASSIS, contract_ports, default_fmu_dir

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
OSP = "http://opensimulationplatform.com/SSP/OSPAnnotations"
DRIVER = "driver"
_ZIP_DATE = (2020, 1, 1, 0, 0, 0)

for prefix, uri in (("ssd", SSD), ("ssc", SSC), ("ssv", SSV), ("osp", OSP)):
    ET.register_namespace(prefix, uri)


def _q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


def _connector(parent: ET.Element, name: str, kind: str, type_: str, unit: str | None) -> None:
    connector = ET.SubElement(parent, _q(SSD, "Connector"), name=name, kind=kind)
    attrs = {"unit": unit} if unit and type_ == "Real" else {}
    ET.SubElement(connector, _q(SSC, type_), attrs)


def _type(variable) -> str:
    if variable.is_real:
        return "Real"
    if variable.is_integer:
        return "Integer"
    return "String" if variable.type == "String" else "Boolean"


def _parameter_set(name: str, values: list[tuple[str, str, object, str | None]]) -> bytes:
    root = ET.Element(_q(SSV, "ParameterSet"), version="1.0", name=name)
    params = ET.SubElement(root, _q(SSV, "Parameters"))
    for var_name, type_, value, unit in values:
        p = ET.SubElement(params, _q(SSV, "Parameter"), name=var_name)
        if type_ == "Real":
            attrs = {"value": repr(float(value))}
            if unit:
                attrs["unit"] = unit
        elif type_ == "Integer":
            attrs = {"value": str(int(value))}
        else:
            attrs = {"value": str(value)}
        ET.SubElement(p, _q(SSV, type_), attrs)
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True)


def contract_unit(unit_name: str, port: str) -> str:
    return contract_ports(unit_name)[port].unit


def _unit_of(port: BoundPort, fallback: str) -> str | None:
    unit = port.variable.unit or fallback
    return None if unit in (None, "1") else unit


def export_ssp(scenario: Scenario, out: str | Path, *, fmu_dir: Path | None = None) -> Path:
    """Write ``scenario`` as an SSP archive at ``out``; returns its path."""
    if scenario.kind != "maneuver":
        raise ScenarioError(scenario.file, "kind", "only a maneuver can be exported as SSP")
    if scenario.parameter_events():
        raise ScenarioError(scenario.file, "events", "parameter events cannot be expressed in SSP 1.0 (motor failures can)")
    from .runner import ensure_fmus

    fmu_dir = Path(fmu_dir) if fmu_dir is not None else default_fmu_dir()
    ensure_fmus(fmu_dir, log=lambda *_: None)
    system = scenario.system(fmu_dir)
    inputs = scenario.inputs(system.rover)
    units = prepare(system, record_diagnostics=False)
    by_name = {u.name: u for u in units}
    try:
        return _write(scenario, Path(out), system, inputs, by_name, fmu_dir)
    finally:
        for fmu in {id(u.fmu): u.fmu for u in units}.values():
            fmu.close()


def _write(scenario, out: Path, system, inputs, by_name: dict[str, BoundUnit], fmu_dir: Path) -> Path:
    n = system.n_wheels
    root = ET.Element(_q(SSD, "SystemStructureDescription"), version="1.0", name=scenario.name)
    sys_el = ET.SubElement(root, _q(SSD, "System"), name="rover", description=scenario.description or scenario.name)
    elements = ET.SubElement(sys_el, _q(SSD, "Elements"))
    connections = ET.SubElement(sys_el, _q(SSD, "Connections"))
    files: dict[str, bytes] = {}
    sources: dict[Path, str] = {}
    used_units: set[str] = set()

    def source_of(unit: BoundUnit) -> str:
        path = unit.fmu.path.resolve()
        if path not in sources:
            name = f"resources/{path.name}"
            if name in sources.values():
                name = f"resources/{len(sources)}_{path.name}"
            sources[path] = name
            files[name] = path.read_bytes()
        return sources[path]

    for unit_name in system.unit_names():
        unit = by_name[unit_name]
        comp = ET.SubElement(elements, _q(SSD, "Component"), name=unit_name, source=source_of(unit), type="application/x-fmu-sharedlibrary")
        connectors = ET.SubElement(comp, _q(SSD, "Connectors"))
        for port in unit.inputs:
            unit_symbol = _unit_of(port, contract_unit(unit_name, port.contract))
            used_units.add(unit_symbol or "")
            _connector(connectors, port.variable.name, "input", "Real", unit_symbol)
        for port in unit.outputs:
            unit_symbol = _unit_of(port, contract_unit(unit_name, port.contract))
            used_units.add(unit_symbol or "")
            _connector(connectors, port.variable.name, "output", "Real", unit_symbol)
        values = [(v.name, _type(v), value, v.unit) for v, value in unit.parameters]
        for var_name, type_, _value, unit_symbol in values:
            _connector(connectors, var_name, "parameter", type_, unit_symbol)
        bindings = ET.SubElement(comp, _q(SSD, "ParameterBindings"))
        ssv_name = f"resources/{unit_name}.ssv"
        ET.SubElement(bindings, _q(SSD, "ParameterBinding"), source=ssv_name)
        files[ssv_name] = _parameter_set(unit_name, values)

    driver_fmu = fmu_dir / "DriverSchedule.fmu"
    driver = ET.SubElement(elements, _q(SSD, "Component"), name=DRIVER, source="resources/DriverSchedule.fmu", type="application/x-fmu-sharedlibrary")
    files["resources/DriverSchedule.fmu"] = driver_fmu.read_bytes()
    driver_connectors = ET.SubElement(driver, _q(SSD, "Connectors"))
    for i in range(1, n + 1):
        _connector(driver_connectors, f"wheel{i}.torque", "output", "Real", "N.m")
        _connector(driver_connectors, f"wheel{i}.steer", "output", "Real", "rad")
    _connector(driver_connectors, "schedule", "parameter", "String", None)
    bindings = ET.SubElement(driver, _q(SSD, "ParameterBindings"))
    ET.SubElement(bindings, _q(SSD, "ParameterBinding"), source=f"resources/{DRIVER}.ssv")
    files[f"resources/{DRIVER}.ssv"] = _parameter_set(DRIVER, [("schedule", "String", encode_schedules(inputs.torque, inputs.steer), None)])

    def connect(src_unit: str, src: BoundPort | tuple[str, float, float], dst_unit: str, dst: BoundPort) -> None:
        src_name, s1, o1 = (src.variable.name, src.scale, src.offset) if isinstance(src, BoundPort) else src
        # contract value c = (v_src - o1)/s1; v_dst = s2 c + o2
        factor = dst.scale / s1
        offset = dst.offset - dst.scale * o1 / s1
        c = ET.SubElement(connections, _q(SSD, "Connection"), startElement=src_unit, startConnector=src_name, endElement=dst_unit,
                          endConnector=dst.variable.name)
        if factor != 1.0 or offset != 0.0:
            ET.SubElement(c, _q(SSC, "LinearTransformation"), factor=repr(factor), offset=repr(offset))

    chassis = by_name[CHASSIS]
    chassis_out = {p.contract: p for p in chassis.outputs}
    chassis_in = {p.contract: p for p in chassis.inputs}
    for i in range(1, n + 1):
        wheel = by_name[f"wheel{i}"]
        w_in = {p.contract: p for p in wheel.inputs}
        w_out = {p.contract: p for p in wheel.outputs}
        for hub in ("hub_z", "hub_vz", "hub_vx", "hub_vy"):
            connect(CHASSIS, chassis_out[f"wheel{i}.{hub}"], f"wheel{i}", w_in[hub])
        for force in ("Fx", "Fy", "Fz"):
            connect(f"wheel{i}", w_out[force], CHASSIS, chassis_in[f"wheel{i}.{force}"])
        connect(DRIVER, (f"wheel{i}.torque", 1.0, 0.0), f"wheel{i}", w_in["torque"])
        connect(DRIVER, (f"wheel{i}.steer", 1.0, 0.0), f"wheel{i}", w_in["steer"])

    units_el = ET.SubElement(root, _q(SSD, "Units"))
    for symbol in sorted(u for u in used_units | {"N.m", "rad"} if u):
        unit_el = ET.SubElement(units_el, _q(SSC, "Unit"), name=symbol)
        ET.SubElement(unit_el, _q(SSC, "BaseUnit"), {k: str(v) for k, v in BASE_UNITS.get(symbol, {}).items()})
    experiment = ET.SubElement(root, _q(SSD, "DefaultExperiment"), startTime="0.0", stopTime=repr(float(scenario.duration)))
    annotations = ET.SubElement(experiment, _q(SSD, "Annotations"))
    annotation = ET.SubElement(annotations, _q(SSC, "Annotation"), type="com.opensimulationplatform")
    algorithm = ET.SubElement(annotation, _q(OSP, "Algorithm"))
    ET.SubElement(algorithm, _q(OSP, "FixedStepAlgorithm"), baseStepSize=repr(float(scenario.step_size)))
    ET.indent(root)
    files["SystemStructure.ssd"] = ET.tostring(root, encoding="utf-8", xml_declaration=True)

    out.parent.mkdir(parents=True, exist_ok=True)
    part = out.with_name(out.name + ".part")
    with zipfile.ZipFile(part, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for name in sorted(files):
            info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, files[name])
    part.replace(out)
    return out
