"""``build-fmus``: package the rover's units (chassis, wheel suspension, driver, terrain, suspension controller, motor, battery) as FMI 2.0 FMUs.

pythonfmu does the packaging; this module makes the result self-contained and
complete:

- the physics packages are bundled under a private package name derived from
  a digest of their source (``rover_wheel_<digest>``), so two FMUs in one
  process, or an FMU beside the installed project, never share a module;
- the model description gets what pythonfmu cannot express: units with
  UnitDefinitions, descriptions, ``initial`` attributes, ModelStructure with
  the true output dependencies and InitialUnknowns, and a GUID derived from
  the same digest (the same source gives the same GUID);
- on Linux with a C compiler, the FMI 2.0 binary is a small type guard
  (``fmu_common/fmi2_guard.c``) in front of pythonfmu's, which answers a get
  or set of the wrong type or of an unknown value reference with fmi2Error
  (pythonfmu has no way for Python to return it);
- the archive is written with fixed timestamps, so rebuilding the same
  source gives byte-identical FMUs.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tempfile
import uuid
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree as ET

import pythonfmu
from pythonfmu.builder import FmuBuilder

from fmu_common.ports import BASE_UNITS, Port, variability

PROJECT_PACKAGES = ("fmu_common", "wheel_fmu", "chassis_fmu", "driver_fmu", "terrain_fmu", "suspension_fmu", "drivetrain_fmu")
_ROOT = Path(__file__).resolve().parents[2]
_GUID_NAMESPACE = uuid.UUID("5b0c8f5e-8a2a-4f57-9a55-2f0f3c1d7e11")
_ZIP_DATE = (2020, 1, 1, 0, 0, 0)
_GUARD_SOURCE = _ROOT / "fmu_common" / "fmi2_guard.c"
_GUARD_TYPES = {"Real": "R", "Integer": "I", "Boolean": "B", "String": "S", "Enumeration": "I"}

@dataclass(frozen=True)
class UnitKind:
    """One FMU this command builds."""

    model_identifier: str
    package: str  # the project package holding the adapter
    module: str  # the adapter module inside it
    prefix: str  # of the private bundle name


KINDS = (
    UnitKind("Chassis", "chassis_fmu", "fmu", "rover_chassis"),
    UnitKind("WheelSuspension", "wheel_fmu", "fmu", "rover_wheel"),
    UnitKind("DriverSchedule", "driver_fmu", "fmu", "rover_driver"),
    UnitKind("Terrain", "terrain_fmu", "fmu", "rover_terrain"),
    UnitKind("SuspensionController", "suspension_fmu", "fmu", "rover_suspension"),
    UnitKind("Motor", "drivetrain_fmu", "motor_unit", "rover_motor"),
    UnitKind("Battery", "drivetrain_fmu", "battery_unit", "rover_battery"),
)


def _sources(kind: UnitKind) -> list[Path]:
    files: list[Path] = []
    for package in ("fmu_common", kind.package):
        files += sorted((_ROOT / package).glob("*.py"))
    return files


def _builder_version(fmi_version: int) -> str:
    if fmi_version == 2:
        return f"pythonfmu {pythonfmu.__version__}"
    import pythonfmu3

    return f"pythonfmu3 {pythonfmu3.__version__}"


def source_digest(kind: UnitKind, fmi_version: int = 2) -> str:
    """Digest of everything that goes into the FMU's behaviour."""
    h = hashlib.sha256()
    h.update(f"{kind.model_identifier} {_builder_version(fmi_version)}\n".encode())
    for path in [*_sources(kind), *((_GUARD_SOURCE,) if fmi_version == 2 else ())]:
        h.update(path.relative_to(_ROOT).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


_IMPORT = re.compile(rf"^(\s*)from ({'|'.join(PROJECT_PACKAGES)})([.\s])", re.MULTILINE)


def _bundle(kind: UnitKind, bundle_name: str, into: Path, fmi_version: int = 2) -> Path:
    """Copy the packages under ``into/bundle_name``, their imports made private; for FMI 3.0 the
    units derive from :mod:`fmu_common.slave3` instead of :mod:`fmu_common.slave`."""
    root = into / bundle_name
    root.mkdir()
    (root / "__init__.py").write_text(f'"""Private copy of the rover-cosim packages the {kind.model_identifier} FMU runs on."""\n')
    for path in _sources(kind):
        if path.name == ("slave3.py" if fmi_version == 2 else "slave.py") and path.parent.name == "fmu_common":
            continue  # the other standard's slave: its library need not be installed where the FMU runs
        target = root / path.parent.name / path.name
        target.parent.mkdir(exist_ok=True)
        text = path.read_text()
        if fmi_version == 3:
            text = text.replace("from fmu_common.slave import", "from fmu_common.slave3 import")
        target.write_text(_IMPORT.sub(rf"\1from {bundle_name}.\2\3", text))
    return root


# pythonfmu 0.7.0 re-executes the entry module at every fmi2Instantiate and then
# releases a reference to the module's namespace that it never took: a module
# whose namespace has few referrers is freed under the next instance, which
# crashes the process. Each execution of this module therefore leaves behind
# one function holding the namespace, which balances that release.
_ENTRY_MODULE = '''"""Entry module of the {model} FMU (generated by build-fmus)."""
globals().setdefault("_namespace_refs", []).append(lambda: None)
from {module} import {model}  # noqa: E402,F401
'''


# pythonfmu3 finds the slave class by reading the entry module for a class statement naming Fmi3Slave.
_ENTRY_MODULE3 = '''"""Entry module of the {model} FMU, FMI 3.0 (generated by build-fmus)."""
from pythonfmu3 import Fmi3Slave
from {module} import {model} as _Unit


class {model}(_Unit, Fmi3Slave):
    """The {model} unit over pythonfmu3."""
'''


def _ports_of(kind: UnitKind) -> list[Port]:
    module = __import__(f"{kind.package}.{kind.module}", fromlist=["PORTS"])
    return module.PORTS


def build_fmu(kind: UnitKind, out_dir: Path, fmi_version: int = 2) -> Path:
    """Build one FMU (FMI ``fmi_version``: 2 or 3) into ``out_dir``; returns its path."""
    digest = source_digest(kind, fmi_version)
    bundle_name = f"{kind.prefix}_{digest[:12]}"
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{kind.model_identifier}.fmu"
    saved_path = list(sys.path)
    with tempfile.TemporaryDirectory(prefix="rover_fmu_build_") as tmp:
        tmp_dir = Path(tmp)
        bundle = _bundle(kind, bundle_name, tmp_dir, fmi_version)
        script = tmp_dir / f"{bundle_name}_slave.py"
        entry = _ENTRY_MODULE if fmi_version == 2 else _ENTRY_MODULE3
        script.write_text(entry.format(model=kind.model_identifier, module=f"{bundle_name}.{kind.package}.{kind.module}"))
        raw = tmp_dir / "raw.fmu"
        try:
            if fmi_version == 2:
                FmuBuilder.build_FMU(script, dest=raw, project_files=[bundle], canGetAndSetFMUstate=True, canSerializeFMUstate=True,
                                     canHandleVariableCommunicationStepSize=True)
            else:
                from pythonfmu3 import FmuBuilder as Fmu3Builder

                raw = Fmu3Builder.build_FMU(script, dest=tmp_dir / "raw3", project_files=[bundle], canGetAndSetFMUState=True,
                                            canSerializeFMUState=True, canHandleVariableCommunicationStepSize=True)
        finally:
            sys.path[:] = saved_path
            for name in [m for m in sys.modules if m == bundle_name or m.startswith(bundle_name)]:
                del sys.modules[name]
        _finish(raw, target, kind, digest, fmi_version)
    return target


def _finish(raw: Path, target: Path, kind: UnitKind, digest: str, fmi_version: int = 2) -> None:
    """Rewrite the archive with the completed model description and fixed timestamps."""
    with zipfile.ZipFile(raw) as src:
        entries = {info.filename: src.read(info) for info in src.infolist() if not info.is_dir()}
    complete = complete_model_description if fmi_version == 2 else complete_model_description3
    entries["modelDescription.xml"] = complete(entries["modelDescription.xml"], _ports_of(kind), kind, digest)
    if fmi_version == 2:
        _guard(entries, kind.model_identifier)
    tmp_target = target.with_name(f"{target.name}.{os.getpid()}.part")  # builds racing in two processes each write their own
    with zipfile.ZipFile(tmp_target, "w", compression=zipfile.ZIP_DEFLATED) as dst:
        for name in sorted(entries):
            info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            dst.writestr(info, entries[name])
    tmp_target.replace(target)


def _guard(entries: dict[str, bytes], model_identifier: str) -> None:
    """Put the type guard in front of pythonfmu's Linux binary (renamed ``<id>_pythonfmu.so``);
    without Linux or a C compiler the FMU keeps pythonfmu's binary alone, and says so."""
    binary = f"binaries/linux64/{model_identifier}.so"
    compiler = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if binary not in entries or not sys.platform.startswith("linux") or compiler is None:
        print(f"build-fmus: {model_identifier}: no type guard (needs Linux and a C compiler): a wrong-type access is"
              " logged and refuses the next step instead of returning fmi2Error", file=sys.stderr)
        return
    import fmpy

    with tempfile.TemporaryDirectory(prefix="rover_fmu_guard_") as tmp:
        (Path(tmp) / "guard_variables.h").write_text(_guard_table(entries["modelDescription.xml"]))
        out = Path(tmp) / "guard.so"
        run = subprocess.run([compiler, "-shared", "-fPIC", "-O2", "-std=c99", f"-DMODEL_IDENTIFIER={model_identifier}", f"-I{tmp}",
                              f"-I{Path(fmpy.__file__).parent / 'c-code'}", str(_GUARD_SOURCE), "-o", str(out), "-ldl"],
                             capture_output=True, text=True)
        if run.returncode != 0:
            raise RuntimeError(f"build-fmus: {model_identifier}: compiling {_GUARD_SOURCE.name} failed:\n{run.stderr}")
        entries[f"binaries/linux64/{model_identifier}_pythonfmu.so"] = entries[binary]
        entries[binary] = out.read_bytes()


def _guard_table(model_description: bytes) -> str:
    """guard_variables.h: every variable's (value reference, type letter, name), sorted by value reference."""
    root = ET.fromstring(model_description)
    variables = sorted((int(v.get("valueReference")), _GUARD_TYPES[v[0].tag], v.get("name")) for v in root.iter("ScalarVariable"))
    rows = []
    for vr, letter, name in variables:
        quoted = name.replace("\\", "\\\\").replace('"', '\\"')
        rows.append(f"    {{{vr}u, '{letter}', \"{quoted}\"}}")
    return "static const GuardVariable VARIABLES[] = {\n" + ",\n".join(rows) + "\n};\n"


def _stamp(root: ET.Element, token: str, digest: str, tool: str) -> None:
    """The reproducible header: the GUID (FMI 2.0) or instantiation token (FMI 3.0) from the digest."""
    root.set(token, "{" + str(uuid.uuid5(_GUID_NAMESPACE, digest)) + "}")
    root.attrib.pop("generationDateAndTime", None)
    root.set("generationTool", f"rover-cosim build-fmus ({tool})")
    root.set("version", digest[:12])


def _complete_variable(variable: ET.Element, typed: ET.Element, port: Port, used_units: set[str]) -> None:
    """Description, variability, initial, start, unit and nominal of one variable from its port row;
    ``typed`` carries the start and unit (the type element in FMI 2.0, the variable in 3.0)."""
    variable.set("description", port.description)
    variable.set("variability", variability(port))
    if port.causality == "output":
        variable.set("initial", "calculated")
        typed.attrib.pop("start", None)
    else:
        variable.attrib.pop("initial", None)
        if port.type == "String":
            if typed is variable:  # FMI 3.0: a String's start is a child element
                for child in list(variable):
                    variable.remove(child)
                ET.SubElement(variable, "Start", value=str(port.start or ""))
            else:
                typed.set("start", str(port.start or ""))
        elif port.start is not None:
            typed.set("start", str(int(port.start)) if port.type == "Integer" else repr(float(port.start)))
    if port.type == "Real" and port.unit != "1":
        typed.set("unit", port.unit)
        used_units.add(port.unit)
    if port.type == "Real" and port.nominal is not None:
        typed.set("nominal", repr(float(port.nominal)))


def _unit_definitions(root: ET.Element, used_units: set[str]) -> None:
    """``UnitDefinitions`` of ``used_units`` after the CoSimulation element (replacing any)."""
    for old in root.findall("UnitDefinitions"):
        root.remove(old)
    if not used_units:
        return
    units = ET.Element("UnitDefinitions")
    for symbol in sorted(used_units):
        ET.SubElement(ET.SubElement(units, "Unit", name=symbol), "BaseUnit", {k: str(v) for k, v in BASE_UNITS[symbol].items()})
    root.insert(list(root).index(root.find("CoSimulation")) + 1, units)


def _dependencies(ports: list[Port], key: dict[str, int]) -> list[tuple[Port, list[int], list[int]]]:
    """Per output: its index or value reference and those of the inputs it depends on while
    stepping, and at initialization (those and every parameter: a host then suspects no loop
    through the other inputs)."""
    parameters = {key[p.name] for p in ports if p.causality == "parameter"}
    rows = []
    for port in ports:
        if port.causality == "output":
            stepping = [key[d] for d in port.depends_on]
            rows.append((port, stepping, sorted(set(stepping) | parameters)))
    return rows


def complete_model_description(xml: bytes, ports: list[Port], kind: UnitKind, digest: str) -> bytes:
    root = ET.fromstring(xml)
    _stamp(root, "guid", digest, f"pythonfmu {pythonfmu.__version__}")
    by_name = {p.name: p for p in ports}
    index_of: dict[str, int] = {}
    used_units: set[str] = set()
    for i, sv in enumerate(root.find("ModelVariables").findall("ScalarVariable"), start=1):
        index_of[sv.get("name")] = i
        _complete_variable(sv, sv[0], by_name[sv.get("name")], used_units)
    _unit_definitions(root, used_units)
    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    outputs_node = ET.SubElement(structure, "Outputs")
    initial_node = ET.SubElement(structure, "InitialUnknowns")
    for port, stepping, initial in _dependencies(ports, index_of):
        index = str(index_of[port.name])
        ET.SubElement(outputs_node, "Unknown", index=index, dependencies=" ".join(map(str, stepping)))
        ET.SubElement(initial_node, "Unknown", index=index, dependencies=" ".join(map(str, initial)))
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True)


def complete_model_description3(xml: bytes, ports: list[Port], kind: UnitKind, digest: str) -> bytes:
    """The FMI 3.0 model description pythonfmu3 wrote, completed as :func:`complete_model_description`
    completes FMI 2.0's; dependencies by value reference (the independent ``time`` is 0)."""
    import pythonfmu3

    root = ET.fromstring(xml)
    _stamp(root, "instantiationToken", digest, f"pythonfmu3 {pythonfmu3.__version__}")
    by_name = {p.name: p for p in ports}
    vr_of: dict[str, int] = {}
    used_units: set[str] = set()
    for var in root.find("ModelVariables"):
        vr_of[var.get("name")] = int(var.get("valueReference"))
        if var.get("name") in by_name:  # not time
            _complete_variable(var, var, by_name[var.get("name")], used_units)
    _unit_definitions(root, used_units)
    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    rows = _dependencies(ports, vr_of)
    for tag, column in (("Output", 1), ("InitialUnknown", 2)):
        for row in rows:
            ET.SubElement(structure, tag, valueReference=str(vr_of[row[0].name]), dependencies=" ".join(map(str, row[column])))
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True)


def build_fmus(out_dir: str | Path = "fmus", fmi_version: int = 2) -> list[Path]:
    """Build every unit of the rover into ``out_dir`` as FMI ``fmi_version`` (2 or 3) co-simulation FMUs."""
    return [build_fmu(kind, Path(out_dir), fmi_version) for kind in KINDS]


def built_fmi_version(out_dir: str | Path = "fmus") -> int:
    """The FMI version (2 or 3) of the FMUs in ``out_dir``: that of the chassis FMU, 2 without one."""
    path = Path(out_dir) / f"{KINDS[0].model_identifier}.fmu"
    if not path.exists():
        return 2
    with zipfile.ZipFile(path) as z:
        return 3 if ET.fromstring(z.read("modelDescription.xml")).get("fmiVersion", "2.0").startswith("3") else 2


def fmus_up_to_date(out_dir: str | Path = "fmus", fmi_version: int = 2) -> bool:
    """True when ``out_dir`` holds FMI ``fmi_version`` FMUs built from the current source."""
    for kind in KINDS:
        path = Path(out_dir) / f"{kind.model_identifier}.fmu"
        if not path.exists():
            return False
        with zipfile.ZipFile(path) as z:
            root = ET.fromstring(z.read("modelDescription.xml"))
        token = root.get("guid" if fmi_version == 2 else "instantiationToken")
        if token != "{" + str(uuid.uuid5(_GUID_NAMESPACE, source_digest(kind, fmi_version))) + "}":
            return False
    return True


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="build-fmus", description="Build the rover's FMUs: Chassis, WheelSuspension, DriverSchedule, Terrain,"
                                          " SuspensionController, Motor and Battery"
        " (FMI 2.0 co-simulation).")
    parser.add_argument("--out", default=None, help="output folder (default: fmus/, for FMI 3.0 fmus3/)")
    parser.add_argument("--fmi-version", type=int, choices=(2, 3), default=2,
                        help="FMI 2.0 (default) or FMI 3.0 co-simulation FMUs (pythonfmu3, the same units)")
    args = parser.parse_args(argv)
    if args.fmi_version == 3 and importlib.util.find_spec("pythonfmu3") is None:
        print("build-fmus: --fmi-version 3 needs pythonfmu3: pip install 'rover-cosim[fmi3]' (or pip install pythonfmu3)", file=sys.stderr)
        return 2
    for path in build_fmus(args.out or ("fmus" if args.fmi_version == 2 else "fmus3"), args.fmi_version):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())

