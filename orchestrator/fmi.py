"""Loading FMUs and calling them: the thin FMI layer of the master.

:class:`FmuFile` opens an FMU archive safely (no entry may leave its private
extraction folder, which is removed on :meth:`FmuFile.close`), reads its model
description and checks that it is a co-simulation FMU of FMI 2.0 or 3.0 with a
binary for this platform. :class:`Instance` wraps one instance with the raw
ctypes functions of fmpy, called with preallocated arrays, and turns every
status worse than a warning into :class:`FmuCallError`.
"""

from __future__ import annotations

import collections
import ctypes
import platform
import shutil
import sys
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any
from xml.etree import ElementTree

from fmpy import calloc, free, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi3 import FMU3Slave

STATUS_NAMES = {0: "OK", 1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal", 5: "Pending"}

_REAL_TYPES = ("Real", "Float64", "Float32")
_INTEGER_TYPES = ("Integer", "Int32", "Int64", "Int16", "Int8", "UInt32", "UInt64", "UInt16", "UInt8", "Enumeration")


class FmuError(Exception):
    """An FMU file that cannot be used, with the file named."""


class FmuCallError(RuntimeError):
    """An FMI function that returned Error, Fatal or Discard (or raised inside a Python unit)."""

    def __init__(self, unit: str, function: str, status: int, time: float | None = None, detail: str = "") -> None:
        self.unit = unit
        self.function = function
        self.status = status
        self.time = time
        when = "" if time is None else f" at t = {time:.6g} s"
        extra = f": {detail}" if detail else ""
        super().__init__(f"{unit}: {function} returned {STATUS_NAMES.get(status, status)}{when}{extra}")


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

    @property
    def is_real(self) -> bool:
        return self.type in _REAL_TYPES

    @property
    def is_integer(self) -> bool:
        return self.type in _INTEGER_TYPES


def _platform_binary_dir() -> tuple[str, str]:
    """(FMI 2 platform folder, FMI 3 platform tuple) of this machine."""
    machine = platform.machine().lower()
    arch3 = {"amd64": "x86_64", "x86_64": "x86_64", "aarch64": "aarch64", "arm64": "aarch64"}.get(machine, machine)
    if sys.platform.startswith("linux"):
        return "linux64", f"{arch3}-linux"
    if sys.platform == "darwin":
        return "darwin64", f"{arch3}-darwin"
    return "win64", f"{arch3}-windows"


def _safe_extract(path: Path, archive: zipfile.ZipFile, target: Path) -> None:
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
            _safe_extract(self.path, archive, self._tmp)
        try:
            version = ElementTree.parse(self._tmp / "modelDescription.xml").getroot().get("fmiVersion")
        except ElementTree.ParseError as exc:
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
            self.variables[v.name] = Variable(
                v.name, int(v.valueReference), v.causality or "local", v.variability or "continuous", v.type,
                unit_name, exponents, factor, offset, v.start,
            )

    def instantiate(self, instance_name: str) -> Instance:
        cls = Fmi2Instance if self.fmi_version == "2.0" else Fmi3Instance
        return cls(self, instance_name)

    def close(self) -> None:
        shutil.rmtree(self._tmp, ignore_errors=True)

    @property
    def unzip_directory(self) -> Path:
        return self._tmp


def real_array(values: list[float]) -> ctypes.Array:
    return (ctypes.c_double * len(values))(*values)


def vr_array(refs: list[int]) -> ctypes.Array:
    return (ctypes.c_uint32 * len(refs))(*refs)


# The units' log messages by instance name. One logger serves every instance
# and lives as long as the process: pythonfmu calls the logger of the last
# instance created, whichever instance speaks (the instance name it passes is
# the speaker's), so a per-instance logger would be called after it was freed.
_MESSAGES: dict[str, collections.deque[tuple[int, str]]] = {}
_CALLBACKS: list[fmi2CallbackFunctions] = []

# Set once an FMU library has been loaded into this process: pythonfmu's
# libraries can corrupt the heap at interpreter shutdown, so entry points then
# leave through os._exit after flushing (see orchestrator.cli.main).
LOADED = False


def _log(_env, instance_name, status: int, _category, message) -> None:
    name = instance_name.decode("utf-8", "replace") if isinstance(instance_name, bytes) else str(instance_name)
    text = message.decode("utf-8", "replace") if isinstance(message, bytes) else str(message)
    _MESSAGES.setdefault(name, collections.deque(maxlen=50)).append((int(status), " ".join(text.split())))


def _callbacks() -> fmi2CallbackFunctions:
    if not _CALLBACKS:
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(_log)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            from fmpy.logging import addLoggerProxy

            addLoggerProxy(ctypes.byref(callbacks))
        except Exception:  # without the proxy fmpy passes the unformatted message
            pass
        _CALLBACKS.append(callbacks)
    return _CALLBACKS[0]


class Instance:
    """One instance of an FMU; ``name`` is the unit name used in messages."""

    def __init__(self, fmu: FmuFile, name: str) -> None:
        global LOADED
        LOADED = True
        self.fmu = fmu
        self.name = name
        self.time: float | None = None
        self._freed = False
        self.messages = _MESSAGES.setdefault(name, collections.deque(maxlen=50))
        self.messages.clear()

    def check(self, function: str, status: int) -> None:
        if status > 1:
            raise FmuCallError(self.name, function, status, self.time, self.last_message())

    def last_message(self) -> str:
        """The unit's most recent log message of status Discard or worse (for error reports)."""
        for status, message in reversed(self.messages):
            if status >= 2:
                return message
        return ""

    # lifecycle and hot path, per FMI version
    def setup(self, start_time: float, stop_time: float) -> None: ...
    def enter_initialization(self) -> None: ...
    def exit_initialization(self) -> None: ...
    def set_real(self, vrs: ctypes.Array, values: ctypes.Array) -> None: ...
    def get_real(self, vrs: ctypes.Array, values: ctypes.Array) -> None: ...
    def do_step(self, t: float, h: float) -> None: ...
    def set_integer(self, vrs: list[int], values: list[int]) -> None: ...

    _prefix = "fmi2"

    def terminate_and_free(self) -> None:
        """Terminate and free the instance, once; the library stays loaded: other
        instances of this FMU may share it, and pythonfmu's must stay loaded."""
        if self._freed:
            return
        self._freed = True
        f = self._slave._functions
        try:
            f[f"{self._prefix}Terminate"](self._component)
        finally:
            f[f"{self._prefix}FreeInstance"](self._component)


class Fmi2Instance(Instance):
    def __init__(self, fmu: FmuFile, name: str) -> None:
        super().__init__(fmu, name)
        md = fmu.model_description
        self._slave = FMU2Slave(guid=md.guid, unzipDirectory=str(fmu.unzip_directory), modelIdentifier=fmu.model_identifier, instanceName=name)
        try:
            self._slave.instantiate(callbacks=_callbacks())
        except Exception as exc:
            raise FmuCallError(name, "fmi2Instantiate", 3, None, str(exc)) from None
        f = self._slave._functions
        self._component = self._slave.component
        # some units (pythonfmu's among them) report their errors only when logging is on
        f["fmi2SetDebugLogging"](self._component, 1, 0, None)
        self._set = f["fmi2SetReal"]
        self._get = f["fmi2GetReal"]
        self._step = f["fmi2DoStep"]
        self._set_int = f["fmi2SetInteger"]

    def setup(self, start_time: float, stop_time: float) -> None:
        self.time = start_time
        self.check("fmi2SetupExperiment", self._slave._functions["fmi2SetupExperiment"](self._component, 0, 0.0, start_time, 1, stop_time))

    def enter_initialization(self) -> None:
        self.check("fmi2EnterInitializationMode", self._slave._functions["fmi2EnterInitializationMode"](self._component))

    def exit_initialization(self) -> None:
        self.check("fmi2ExitInitializationMode", self._slave._functions["fmi2ExitInitializationMode"](self._component))

    def set_real(self, vrs: ctypes.Array, values: ctypes.Array) -> None:
        status = self._set(self._component, vrs, len(vrs), values)
        if status > 1:
            self.check("fmi2SetReal", status)

    def get_real(self, vrs: ctypes.Array, values: ctypes.Array) -> None:
        status = self._get(self._component, vrs, len(vrs), values)
        if status > 1:
            self.check("fmi2GetReal", status)

    def do_step(self, t: float, h: float) -> None:
        self.time = t
        status = self._step(self._component, t, h, 1)
        if status > 1:
            self.check("fmi2DoStep", status)

    def set_integer(self, vrs: list[int], values: list[int]) -> None:
        arr = (ctypes.c_int * len(values))(*values)
        self.check("fmi2SetInteger", self._set_int(self._component, vr_array(vrs), len(vrs), arr))



class Fmi3Instance(Instance):
    _prefix = "fmi3"

    def __init__(self, fmu: FmuFile, name: str) -> None:
        super().__init__(fmu, name)
        md = fmu.model_description
        self._slave = FMU3Slave(
            guid=md.instantiationToken, unzipDirectory=str(fmu.unzip_directory), modelIdentifier=fmu.model_identifier, instanceName=name
        )
        try:
            self._slave.instantiate()
        except Exception as exc:
            raise FmuCallError(name, "fmi3InstantiateCoSimulation", 3, None, str(exc)) from None
        f = self._slave._functions
        self._component = self._slave.component
        self._set = f["fmi3SetFloat64"]
        self._get = f["fmi3GetFloat64"]
        self._step = f["fmi3DoStep"]
        self._flags = [ctypes.c_bool() for _ in range(3)]
        self._last_time = ctypes.c_double()
        self._start = 0.0
        self._stop = 0.0

    def setup(self, start_time: float, stop_time: float) -> None:
        self.time = start_time
        self._start, self._stop = start_time, stop_time

    def enter_initialization(self) -> None:
        f = self._slave._functions["fmi3EnterInitializationMode"]
        self.check("fmi3EnterInitializationMode", f(self._component, False, 0.0, self._start, True, self._stop))

    def exit_initialization(self) -> None:
        self.check("fmi3ExitInitializationMode", self._slave._functions["fmi3ExitInitializationMode"](self._component))

    def set_real(self, vrs: ctypes.Array, values: ctypes.Array) -> None:
        status = self._set(self._component, vrs, len(vrs), values, len(values))
        if status > 1:
            self.check("fmi3SetFloat64", status)

    def get_real(self, vrs: ctypes.Array, values: ctypes.Array) -> None:
        status = self._get(self._component, vrs, len(vrs), values, len(values))
        if status > 1:
            self.check("fmi3GetFloat64", status)

    def do_step(self, t: float, h: float) -> None:
        self.time = t
        event, terminate, early = self._flags
        status = self._step(
            self._component, t, h, True, ctypes.byref(event), ctypes.byref(terminate), ctypes.byref(early), ctypes.byref(self._last_time)
        )
        if status > 1:
            self.check("fmi3DoStep", status)
        if terminate.value:
            raise FmuCallError(self.name, "fmi3DoStep", 0, t, "the unit asked to terminate the simulation")

    def set_integer(self, vrs: list[int], values: list[int]) -> None:
        self._slave.setInt32(vrs, values)

