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


#: Modules (and packages) that keep their own tolerances for now: the multibody redesign and the
#: force kernels (see solver/tolerances.py).
_OWN_TOLERANCES = {
    "multibody.py", "contact.py", "bodies.py", "joints.py", "system.py", "force_elements.py",
    "items.py", "markers.py", "contact", "forces",
}


def _threshold_literals(path: Path) -> list[tuple[int, float]]:
    """Float literals below 1e-6 inside comparisons (tolerances written in place), except the
    1e-300 guards against division by zero."""
    tree = ast.parse(path.read_text(), filename=str(path))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            for sub in ast.walk(node):
                if (
                    isinstance(sub, ast.Constant)
                    and isinstance(sub.value, float)
                    and 0 < sub.value < 1e-6
                    and sub.value != 1e-300
                ):
                    out.append((sub.lineno, sub.value))
    return out


def test_solver_tolerances_live_in_solver_tolerances():
    files = [
        f
        for f in sorted((ROOT / "solver").rglob("*.py"))
        if not _OWN_TOLERANCES & set(f.relative_to(ROOT).parts)
    ]
    offenders = {str(f.relative_to(ROOT)): lits for f in files if (lits := _threshold_literals(f))}
    assert offenders == {}
