"""``rover-cosim check``: compliance checks of FMUs, one table of named checks per FMU.

Static checks run in this process: the archive loads, fmpy's model
description validation, and the port contract of model §5 for an FMU that
offers rover-unit ports. The dynamic checks (a smoke co-simulation, the FMU
state round trip and serialization, reset, two instances side by side, a
zero-length and a large step) run in a child process, so an FMU that crashes
fails its checks instead of taking the checker down. When FMU Manipulation
Toolbox's ``fmutool`` (XSD schema and semantic checks) or the FMI Compliance
Checker (``fmuCheck.linux64`` or ``fmuCheck``) is on PATH, its verdict is added.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

from ..fmi import FmuError, FmuFile, instantiate, real_array, vr_array
from .host import host_environment

PASS, FAIL, SKIP, WARN = "pass", "fail", "skip", "warn"  # a warning is information: it does not fail the FMU
DYNAMIC_CHECKS = ("smoke co-simulation", "state round trip", "state serialization", "reset", "two instances", "zero-length step", "large step")


@dataclass
class Check:
    name: str
    status: str
    reason: str = ""


def unit_kind(fmu: FmuFile) -> str | None:
    """'chassis', 'wheel', 'driver', 'terrain', 'suspension', 'motor' or 'battery' for an FMU that offers that
    unit's contract ports."""
    names = fmu.variables
    if "torque_command" in names and "torque_scale" in names:
        return "motor"
    if "motor1.power" in names and "torque_scale" in names:
        return "battery"
    if "wheel1.damping" in names and "wheel1.vz_unsprung" in names:
        return "suspension"
    if "wheel1.hub_z" in names or "wheel1.Fx" in names:
        return "chassis"
    if "wheel1.terrain_z" in names and "grade_pitch" in names:
        return "terrain"
    if "hub_vx" in names or ("Fx" in names and "torque" in names):
        return "wheel"
    if "schedule" in names and "wheel1.torque" in names:
        return "driver"
    return None


def contract_checks(fmu: FmuFile) -> Check:
    from ..rover.spec import PortMapping, contract_ports
    from ..rover.topology import PortNeeds, resolve_port

    kind = unit_kind(fmu)
    if kind is None:
        return Check("port contract", SKIP, "offers no rover-unit ports")
    if kind == "driver":
        return Check("port contract", SKIP, "driver schedule: no contract of its own")
    problems: list[str] = []
    name = {"chassis": "chassis", "terrain": "terrain", "suspension": "suspension", "motor": "motor1", "battery": "battery"}.get(kind, "wheel1")
    contract = contract_ports(name)
    n = 4
    per_wheel = {"chassis": "hub_z", "terrain": "terrain_z", "suspension": "damping"}.get(kind)
    while per_wheel and f"wheel{n + 2}.{per_wheel}" in fmu.variables:
        n += 2
    while kind == "battery" and f"motor{n + 1}.power" in fmu.variables:
        n += 1
    motored = tuple(range(1, n + 1)) if kind == "battery" else ()
    active = kind == "suspension" and "wheel1.actuator_command" in fmu.variables  # a controller with the active laws of §14
    wanted = [(port, causality) for port, causality, _ in PortNeeds(n, motored=motored, active=active).wanted(name)]
    for port, causality in wanted:
        resolve_port(kind, fmu, port, PortMapping(port), causality, contract[port].unit, problems)
    if problems:
        return Check("port contract", FAIL, f"{len(problems)} problem(s): " + "; ".join(p.split(": ", 1)[-1] for p in problems[:5]))
    section = {"terrain": "§7", "suspension": "§9 and §14" if active else "§9", "motor": "§13", "battery": "§13"}.get(kind, "§5")
    return Check("port contract", PASS, f"every {kind} port of model {section} (docs/model.md), with causality and unit")


def _child(path: str) -> list[Check]:
    """The dynamic checks, run in a separate process by :func:`check_fmu`."""
    fmu = FmuFile(path)
    checks = _DynamicChecks(fmu)
    results = [checks.attempt(name) for name in DYNAMIC_CHECKS]
    fmu.close()
    return results


class _DynamicChecks:
    """The checks that instantiate and step one FMU; each method gives (status, reason)."""

    def __init__(self, fmu: FmuFile) -> None:
        self.fmu = fmu
        self.outputs = [v for v in fmu.variables.values() if v.causality == "output" and v.is_real]
        self.out_vrs = vr_array([v.value_reference for v in self.outputs])
        self.cosim = fmu.model_description.coSimulation
        self.fmi2 = fmu.fmi_version == "2.0"
        self.bodies = dict(zip(DYNAMIC_CHECKS, (self.smoke, self.state_round_trip, self.serialization, self.reset,
                                                self.two_instances, self.zero_step, self.large_step)))

    def attempt(self, name: str) -> Check:
        try:
            status, reason = self.bodies[name]()
        except Exception as exc:  # any failure of the FMU is this check's failure
            status, reason = FAIL, f"{type(exc).__name__}: {exc}"
        return Check(name, status, reason)

    def started(self, name: str):
        inst = instantiate(self.fmu, name)
        inst.setup(0.0, 10.0)
        inst.enter_initialization()
        inst.exit_initialization()
        return inst

    def run(self, inst, steps: int, h: float = 1e-3, t0: float = 0.0) -> list[list[float]]:
        rows = []
        values = real_array([0.0] * len(self.outputs))
        for k in range(steps):
            inst.do_step(t0 + k * h, h)
            inst.get_real(self.out_vrs, values)
            rows.append(values[:])
        return rows

    def _not_finite(self, row: list[float]) -> list[str]:
        return [v.name for v, x in zip(self.outputs, row) if not math.isfinite(x)]

    def smoke(self) -> tuple[str, str]:
        inst = self.started("smoke")
        rows = self.run(inst, 100)
        inst.terminate_and_free()
        bad = self._not_finite(rows[-1])
        return (FAIL, f"not finite after 0.1 s: {', '.join(bad[:5])}") if bad else (PASS, f"100 steps of 1 ms, {len(self.outputs)} outputs finite")

    def restore_check(self, capability: bool, capability_name: str, serialize: bool) -> tuple[str, str]:
        """Save the state after 20 steps, run 30 more, restore (through bytes if
        ``serialize``), run them again: the outputs must be bit-identical."""
        if not capability:
            return SKIP, f"{capability_name} is false"
        inst = self.started("state")
        self.run(inst, 20)
        slave = inst._slave
        # fmpy names the calls after the standard: getFMUstate (FMI 2.0), getFMUState (FMI 3.0)
        get, put, free, save, load = ((slave.getFMUstate, slave.setFMUstate, slave.freeFMUstate, slave.serializeFMUstate,
                                       slave.deSerializeFMUstate) if self.fmi2 else
                                      (slave.getFMUState, slave.setFMUState, slave.freeFMUState, slave.serializeFMUState,
                                       slave.deserializeFMUState))
        state = get()
        blob = save(state) if serialize else None
        first = self.run(inst, 30, t0=0.02)
        restored = load(blob) if serialize else state
        put(restored)
        again = self.run(inst, 30, t0=0.02)
        free(state)
        if serialize:
            free(restored)
        inst.terminate_and_free()
        how = f"{len(blob)} bytes; bit-identical after deserializing" if serialize else "restore then 30 steps: bit-identical outputs"
        return (PASS, how) if first == again else (FAIL, "outputs after restoring the state differ")

    def state_round_trip(self) -> tuple[str, str]:  # fmpy reads FMI 3.0's canGetAndSetFMUState into the same attribute
        return self.restore_check(self.cosim.canGetAndSetFMUstate, "canGetAndSetFMUstate", serialize=False)

    def serialization(self) -> tuple[str, str]:
        return self.restore_check(self.cosim.canSerializeFMUstate, "canSerializeFMUstate", serialize=True)

    def reset(self) -> tuple[str, str]:
        inst = self.started("reset")
        first = self.run(inst, 30)
        status = inst._slave.reset()
        inst.setup(0.0, 10.0)
        inst.enter_initialization()
        inst.exit_initialization()
        again = self.run(inst, 30)
        inst.terminate_and_free()
        if status not in (None, 0):
            return FAIL, f"fmi2Reset returned {status}"
        return (PASS, "same outputs after reset") if first == again else (FAIL, "outputs after reset differ from a fresh start")

    def two_instances(self) -> tuple[str, str]:
        alone = self.started("alone")
        expected = self.run(alone, 30)
        alone.terminate_and_free()
        a, b = self.started("a"), self.started("b")
        rows_a, rows_b = [], []
        values = real_array([0.0] * len(self.outputs))
        for k in range(30):
            for inst, rows in ((a, rows_a), (b, rows_b)):
                inst.do_step(k * 1e-3, 1e-3)
                inst.get_real(self.out_vrs, values)
                rows.append(values[:])
        a.terminate_and_free()
        b.terminate_and_free()
        ok = rows_a == expected and rows_b == expected
        return (PASS, "interleaved instances match a lone one") if ok else (FAIL, "interleaved instances differ from a lone one")

    def zero_step(self) -> tuple[str, str]:
        inst = self.started("zero")
        self.run(inst, 5)
        values = real_array([0.0] * len(self.outputs))
        inst.get_real(self.out_vrs, values)
        before = values[:]
        try:
            inst.do_step(0.005, 0.0)
        except Exception as exc:
            inst.terminate_and_free()
            if self.fmu.fmi_version.startswith("2"):  # FMI 2.0 lets an FMU require communicationStepSize > 0
                return WARN, f"refused ({type(exc).__name__}: {exc}); FMI 2.0 allows it, some masters step by 0 to settle events"
            raise
        inst.get_real(self.out_vrs, values)
        inst.terminate_and_free()
        return (PASS, "accepted; outputs unchanged") if values[:] == before else (FAIL, "a zero-length step changed the outputs")

    def large_step(self) -> tuple[str, str]:
        inst = self.started("large")
        rows = self.run(inst, 2, h=1.0)
        inst.terminate_and_free()
        bad = self._not_finite(rows[-1])
        return (FAIL, f"not finite after two 1 s steps: {', '.join(bad[:5])}") if bad else (PASS, "two 1 s steps, outputs finite")


def _fmucheck(path: Path, fmi_version: str) -> Check | None:
    exe = shutil.which("fmuCheck.linux64") or shutil.which("fmuCheck")
    if exe is None:
        return None
    if not fmi_version.startswith(("1.", "2.")):
        return Check("FMI Compliance Checker", SKIP, f"{Path(exe).name} reads FMI 1.0 and 2.0 only; this FMU is FMI {fmi_version}")
    done = subprocess.run([exe, "-h", "0.001", "-s", "1", str(path)], capture_output=True, text=True, timeout=300, env=host_environment())
    text = done.stdout + done.stderr
    checker = re.search(r"Checker reported:?\s*(\d+)\s+warning\(s\),?\s*(\d+)\s+error\(s\)", text, re.IGNORECASE)
    reported = re.search(r"FMU reported:?\s*(\d+)\s+warning\(s\)\s+and\s+error\(s\)", text, re.IGNORECASE)
    warnings, errors = (checker.group(1), checker.group(2)) if checker else ("?", "?")  # "?": the checker printed no count
    by_fmu = reported.group(1) if reported else "?"
    summary = (f"{Path(exe).name}: exit {done.returncode}; checker {warnings} warning(s), {errors} error(s);"
               f" FMU {by_fmu} warning(s) and error(s)")
    ok = done.returncode == 0 and warnings == errors == by_fmu == "0"
    return Check("FMI Compliance Checker", PASS if ok else FAIL, summary)


def _xsd_check(path: Path) -> Check | None:
    """FMU Manipulation Toolbox's schema and semantic checks, when ``fmutool`` is installed."""
    exe = shutil.which("fmutool")
    if exe is None:
        return None
    done = subprocess.run([exe, "-input", str(path), "-check"], capture_output=True, text=True, timeout=300)
    text = done.stdout + done.stderr
    compliant = "seems to be compliant" in text and "No semantic error" in text
    if done.returncode == 0 and compliant:
        return Check("XSD schema and semantics", PASS, "fmutool (FMU Manipulation Toolbox): compliant, no semantic error")
    problems = [line.split("|", 1)[-1].strip() for line in text.splitlines() if "ERROR" in line or "WARNING" in line]
    return Check("XSD schema and semantics", FAIL, "fmutool: " + ("; ".join(problems[:3]) or f"exit code {done.returncode}"))


def check_fmu(path: str | Path, *, timeout: float = 300.0) -> list[Check]:
    """Every check of one FMU; never raises for a broken FMU."""
    path = Path(path)
    checks: list[Check] = []
    try:
        fmu = FmuFile(path)
    except FmuError as exc:
        reason = str(exc).split(": ", 1)[-1]
        skipped = ("model description", "port contract", *DYNAMIC_CHECKS)
        return [Check("loads", FAIL, reason)] + [Check(n, SKIP, "the FMU does not load") for n in skipped]
    fmi_version = fmu.fmi_version
    checks.append(Check("loads", PASS, f"FMI {fmi_version} co-simulation, {len(fmu.variables)} variables"))
    try:
        from fmpy.validation import validate_fmu

        problems = validate_fmu(str(path))
        checks.append(Check("model description", FAIL if problems else PASS, "; ".join(problems[:5]) if problems else "fmpy validation: no problem"))
        checks.append(contract_checks(fmu))
    finally:
        fmu.close()
    done = subprocess.run([sys.executable, "-m", "orchestrator.tools.compliance", "--child", str(path)], capture_output=True, text=True,
                          timeout=timeout, env={**os.environ, "PYTHONFAULTHANDLER": "1"})
    try:
        checks += [Check(**c) for c in json.loads(done.stdout.strip().splitlines()[-1])]
    except (ValueError, IndexError, TypeError):
        how = f"signal {-done.returncode}" if done.returncode < 0 else f"exit code {done.returncode}"
        tail = (done.stderr.strip().splitlines() or [""])[-1][:200]
        checks += [Check(n, FAIL, f"the FMU crashed the checking process ({how}) {tail}".strip()) for n in DYNAMIC_CHECKS]
    checks += [c for c in (_xsd_check(path), _fmucheck(path, fmi_version)) if c is not None]
    return checks


def format_checks(path: Path, checks: list[Check]) -> str:
    width = max(len(c.name) for c in checks)
    lines = [f"{path}"]
    lines += [f"  {c.name:<{width}}  {c.status.upper():<4}  {c.reason}" for c in checks]
    return "\n".join(lines)


def as_json(results: dict[str, list[Check]]) -> str:
    return json.dumps({str(p): [asdict(c) for c in checks] for p, checks in results.items()}, indent=2)


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--child":
        print(json.dumps([asdict(c) for c in _child(sys.argv[2])]))
