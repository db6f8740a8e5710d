"""The packages' layers: imports run gaitor_env <- expert <- gaitor, and what one package uses
of another is that package's public API (no private names)."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("gaitor_env", "expert", "gaitor")  # each may import only those before it
HEAVY = {"gaitor_env": ("torch", "stable_baselines3")}  # the ground floor stays light


def imports(path: Path):
    """(line, module, names) of every import in a file, at any depth."""
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name, ()
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.lineno, node.module, tuple(a.name for a in node.names)


def violations(package: str, files) -> list[str]:
    allowed = LAYERS[:LAYERS.index(package) + 1]
    found = []
    for path in files:
        for line, module, names in imports(path):
            top = module.split(".")[0]
            where = f"{path.name}:{line} imports {module}"
            if top in LAYERS and top not in allowed:
                found.append(f"{where} (against {' <- '.join(LAYERS)})")
            if top in HEAVY.get(package, ()):
                found.append(f"{where} ({package} must not need {top})")
            private = [n for n in names if n.startswith("_") and not n.startswith("__")]
            if top in LAYERS and top != package and private:
                found.append(f"{where}: private {private}")
            if top in LAYERS and top != package and any(
                    part.startswith("_") for part in module.split(".")):
                found.append(f"{where}: a private module")
    return found


@pytest.mark.parametrize("package", LAYERS)
def test_imports_run_one_way_through_public_names(package):
    assert violations(package, sorted((ROOT / package).rglob("*.py"))) == []


def test_the_check_sees_wrong_way_heavy_and_private_imports(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("import numpy\nfrom gaitor.policy import GaitorPolicy\n"
                   "from expert.footstep import _private\nimport torch\n"
                   "def f():\n    import expert.wbc._solver\n")
    found = violations("gaitor_env", [bad])
    assert len(found) == 6  # gaitor; expert (also private); torch; expert (a private module)
    assert violations("gaitor", [bad]) == [
        "bad.py:3 imports expert.footstep: private ['_private']",
        "bad.py:6 imports expert.wbc._solver: a private module"]
