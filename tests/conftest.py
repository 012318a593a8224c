from pathlib import Path

import pytest

from orchestrator.build import build_fmus


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    """The project's FMUs, built once per test session."""
    out = tmp_path_factory.mktemp("fmus")
    build_fmus(out)
    return out
