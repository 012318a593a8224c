import os
import sys
from pathlib import Path

import pytest

from orchestrator import fmi
from orchestrator.tools.build import build_fmus


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    """The project's FMUs, built once per test session."""
    out = tmp_path_factory.mktemp("fmus")
    build_fmus(out)
    return out


# pythonfmu's libraries can corrupt the heap while the interpreter shuts down
# ("corrupted double-linked list" after every test passed); once the session
# is over and reported, leave without that teardown.
_SESSION: dict[str, int] = {}


def pytest_sessionfinish(session, exitstatus):
    _SESSION["status"] = int(exitstatus)


def pytest_unconfigure(config):
    if "status" in _SESSION and fmi.libraries_loaded():
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_SESSION["status"])
