"""The solver stands on its own: no module under solver/ imports icada (data flows icada -> solver)."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def test_solver_never_imports_icada():
    files = sorted((ROOT / "solver").rglob("*.py"))
    assert files, "solver/ has no modules"
    offenders = [str(f.relative_to(ROOT)) for f in files if "icada" in _imported_modules(f)]
    assert offenders == []
