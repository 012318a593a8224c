"""The orchestrator's layers: each module imports only its own layer and the ones below."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent / "orchestrator"
LAYERS = ["fmi", "cosim", "ssp", "rover", "tools", "apps"]


def _imported_layers(path: Path) -> set[str]:
    package = path.relative_to(ROOT.parent).with_suffix("").parts[:-1]  # ('orchestrator', 'rover')
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                parts = [*base, *(node.module.split(".") if node.module else [])]
                if not node.module:  # from .. import fmi
                    parts += [alias.name for alias in node.names]
            else:
                parts = (node.module or "").split(".")
        elif isinstance(node, ast.Import):
            parts = node.names[0].name.split(".")
        else:
            continue
        if len(parts) > 1 and parts[0] == "orchestrator" and parts[1] in LAYERS:
            found.add(parts[1])
    return found


def test_no_module_imports_a_layer_above_its_own():
    offences = []
    for path in sorted(ROOT.rglob("*.py")):
        layer = path.relative_to(ROOT).parts[0]
        if layer not in LAYERS:
            continue
        for other in _imported_layers(path):
            if LAYERS.index(other) > LAYERS.index(layer):
                offences.append(f"{path.relative_to(ROOT)} imports orchestrator.{other}")
    assert not offences, offences


def test_the_engine_knows_nothing_of_rovers():
    for path in (ROOT / "cosim").rglob("*.py"):
        text = path.read_text().replace("rover-cosim", "")  # the package name, in messages
        for word in ("wheel", "chassis", "rover", "driver"):
            assert word not in text.lower(), f"{path.name} mentions {word!r}"
