"""Running the Python-built FMUs in a host process that is not Python.

pythonfmu's binaries do not link libpython: they expect Python in the process
already. A C host (the FMI Compliance Checker, a Simulink-like importer) must
preload libpython, and the embedded interpreter finds its home through the
first ``python3`` on PATH, which must be this environment's.
``rover-cosim host-env`` prints the settings; ``rover-cosim host-run -- CMD``
runs CMD with them.
"""

from __future__ import annotations

import os
import sys
import sysconfig
from pathlib import Path


def libpython() -> Path | None:
    """This interpreter's shared libpython, or None when it was built without one."""
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        return None
    libdir = Path(sysconfig.get_config_var("LIBDIR") or "")
    for name in (sysconfig.get_config_var("INSTSONAME"), sysconfig.get_config_var("LDLIBRARY")):
        if name and (libdir / name).is_file():
            return libdir / name
    return None


def host_environment(base: dict[str, str] | None = None) -> dict[str, str]:
    """``base`` (default: this process's environment) with libpython preloaded and
    this interpreter's ``bin/`` first on PATH."""
    env = dict(os.environ if base is None else base)
    lib = libpython()
    if lib is None:
        raise RuntimeError(
            f"{sys.executable} has no shared libpython (built without --enable-shared): "
            "pythonfmu FMUs cannot run in a non-Python host with this interpreter"
        )
    preload = env.get("LD_PRELOAD", "")
    if str(lib) not in preload.split(":"):
        env["LD_PRELOAD"] = f"{lib}:{preload}" if preload else str(lib)
    bindir = str(Path(sys.executable).parent)
    path = env.get("PATH", "")
    if path.split(":")[:1] != [bindir]:
        env["PATH"] = f"{bindir}:{path}" if path else bindir
    return env


def shell_exports() -> str:
    env = host_environment({"PATH": "$PATH"})
    preload = env["LD_PRELOAD"]
    return f'export LD_PRELOAD="{preload}${{LD_PRELOAD:+:$LD_PRELOAD}}"\nexport PATH="{env["PATH"]}"'
