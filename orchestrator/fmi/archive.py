"""FMU archives: safe extraction, the model description and its variables.

:class:`FmuFile` opens an FMU archive safely (no entry may leave its private
extraction folder, which is removed on :meth:`FmuFile.close`), reads its model
description and checks that it is a co-simulation FMU of FMI 2.0 or 3.0 with a
binary for this platform. Every variable comes with its unit resolved to SI
base-unit exponents, and each output with the inputs it depends on directly.
"""

from __future__ import annotations

import math
import platform
import shutil
import sys
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any
from xml.etree import ElementTree

from fmpy import read_model_description

_REAL_TYPES = ("Real", "Float64", "Float32")
_INTEGER_TYPES = ("Integer", "Int32", "Int64", "Int16", "Int8", "UInt32", "UInt64", "UInt16", "UInt8", "Enumeration")


class FmuError(Exception):
    """An FMU file that cannot be used, with the file named."""


@dataclass(frozen=True)
class Variable:
    """One model variable, with its unit resolved to SI base-unit exponents."""

    name: str
    value_reference: int
    causality: str
    variability: str
    type: str
    unit: str | None
    base_exponents: tuple[tuple[str, int], ...] | None  # None: no unit declared
    factor: float  # SI value = factor * value + offset
    offset: float
    start: Any
    depends_on: tuple[str, ...] | None = None  # outputs: inputs with direct feedthrough; None: not declared (any input)
    dimensions: tuple[str, ...] = ()  # FMI 3.0 arrays: each dimension's size or the structural parameter giving it
    nominal: float | None = None  # a Real's declared nominal magnitude, in the variable's unit (None: not declared)

    @property
    def is_array(self) -> bool:
        return bool(self.dimensions)

    @property
    def is_real(self) -> bool:
        return self.type in _REAL_TYPES

    @property
    def is_integer(self) -> bool:
        return self.type in _INTEGER_TYPES

    @property
    def kind(self) -> str:
        """'Real', 'Integer', 'Boolean' or 'String' (the FMI 2 type families)."""
        if self.is_real:
            return "Real"
        if self.is_integer:
            return "Integer"
        return "Boolean" if self.type in ("Boolean",) else "String" if self.type == "String" else self.type

    def to_si(self, value: float) -> float:
        return self.factor * value + self.offset


def _nominal(declared: str | None) -> float | None:
    """A declared nominal as a positive number; None where absent or unusable (the standard then assumes 1)."""
    try:
        value = abs(float(declared)) if declared is not None else None
    except ValueError:
        return None
    return value if value is not None and math.isfinite(value) and value > 0.0 else None


def _platform_binary_dir() -> tuple[str, str]:
    """(FMI 2 platform folder, FMI 3 platform tuple) of this machine."""
    machine = platform.machine().lower()
    arch3 = {"amd64": "x86_64", "x86_64": "x86_64", "aarch64": "aarch64", "arm64": "aarch64"}.get(machine, machine)
    if sys.platform.startswith("linux"):
        return "linux64", f"{arch3}-linux"
    if sys.platform == "darwin":
        return "darwin64", f"{arch3}-darwin"
    return "win64", f"{arch3}-windows"


def safe_extract(path: Path, archive: zipfile.ZipFile, target: Path) -> None:
    root = target.resolve()
    for info in archive.infolist():
        name = info.filename
        pure = PurePosixPath(name.replace("\\", "/"))
        if pure.is_absolute() or ":" in name or ".." in pure.parts:
            raise FmuError(f"{path}: archive entry {name!r} would be written outside the extraction folder")
        destination = (root / pure).resolve()
        if root not in destination.parents and destination != root:
            raise FmuError(f"{path}: archive entry {name!r} would be written outside the extraction folder")
    archive.extractall(root)


class FmuFile:
    """An FMU archive opened for co-simulation.

    Raises :class:`FmuError` naming the file when it is missing, not a zip
    archive, unsafe, lacks or has a malformed model description, is not a
    co-simulation FMU of FMI 2.0/3.0, or has no binary for this platform.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise FmuError(f"{self.path}: no such FMU file")
        if not zipfile.is_zipfile(self.path):
            raise FmuError(f"{self.path}: not an FMU (not a zip archive)")
        self._tmp = Path(tempfile.mkdtemp(prefix="rover_fmu_"))
        try:
            self._open()
        except BaseException:
            self.close()
            raise

    def _open(self) -> None:
        with zipfile.ZipFile(self.path) as archive:
            if "modelDescription.xml" not in archive.namelist():
                raise FmuError(f"{self.path}: no modelDescription.xml in the archive")
            safe_extract(self.path, archive, self._tmp)
        try:
            version = ElementTree.parse(self._tmp / "modelDescription.xml").getroot().get("fmiVersion")
        except (ElementTree.ParseError, LookupError, UnicodeError) as exc:  # LookupError: an unknown encoding declared
            raise FmuError(f"{self.path}: malformed modelDescription.xml: {exc}") from None
        if version not in ("2.0", "3.0"):
            raise FmuError(f"{self.path}: FMI version {version} is not supported (expected 2.0 or 3.0)")
        try:
            md = read_model_description(str(self._tmp / "modelDescription.xml"), validate=False)
        except Exception as exc:  # fmpy raises plain Exceptions and lxml errors
            raise FmuError(f"{self.path}: malformed modelDescription.xml: {exc}") from None
        if md.coSimulation is None:
            kinds = ", ".join(k for k in ("modelExchange", "scheduledExecution") if getattr(md, k, None) is not None) or "none"
            raise FmuError(f"{self.path}: not a co-simulation FMU (it supports: {kinds})")
        self.model_description = md
        self.fmi_version = md.fmiVersion
        self.model_identifier = md.coSimulation.modelIdentifier
        folder2, folder3 = _platform_binary_dir()
        binaries = self._tmp / "binaries" / (folder2 if md.fmiVersion == "2.0" else folder3)
        suffix = ".so" if sys.platform.startswith("linux") else ".dylib" if sys.platform == "darwin" else ".dll"
        library = binaries / f"{self.model_identifier}{suffix}"
        if not library.is_file():
            raise FmuError(f"{self.path}: no binary for this platform (expected {library.relative_to(self._tmp)})")
        units = {u.name: u for u in (md.unitDefinitions or [])}
        declared = {u.variable.name: u.dependencies for u in md.outputs if u.variable is not None}
        self.variables: dict[str, Variable] = {}
        for v in md.modelVariables:
            unit_name = v.unit or (v.declaredType.unit if getattr(v, "declaredType", None) is not None else None)
            exponents = None
            factor, offset = 1.0, 0.0
            if unit_name:
                unit = units.get(unit_name)
                if unit is not None and unit.baseUnit is not None:
                    base = unit.baseUnit
                    exponents = tuple((k, int(getattr(base, k))) for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad") if int(getattr(base, k)))
                    factor, offset = float(base.factor), float(base.offset)
            causality = v.causality or "local"
            deps = declared.get(v.name)
            depends_on = None if deps is None else tuple(d.name for d in deps if d.causality == "input")
            dimensions = tuple(str(d.start) if d.start is not None else (d.variable.name if d.variable is not None else "?")
                               for d in (getattr(v, "dimensions", None) or []))
            declared_type = getattr(v, "declaredType", None)
            nominal = getattr(v, "nominal", None) or (getattr(declared_type, "nominal", None) if declared_type is not None else None)
            self.variables[v.name] = Variable(
                v.name, int(v.valueReference), causality, v.variability or "continuous", v.type,
                unit_name, exponents, factor, offset, v.start, depends_on, dimensions, _nominal(nominal),
            )

    def close(self) -> None:
        shutil.rmtree(self._tmp, ignore_errors=True)

    @property
    def unzip_directory(self) -> Path:
        return self._tmp


