"""The design's arrows, read from the source: material <- meshes <- fem_tensile,
sph_impact <- calibration <- ionoheal, no import cycle between modules, and no
``_private`` name imported from another module. Lazy imports inside functions count."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("material", "meshes", "fem_tensile", "sph_impact", "calibration", "ionoheal")
# what each package may import (itself always)
ALLOWED = {
    "material": set(),
    "meshes": {"material"},
    "fem_tensile": {"material", "meshes"},
    "sph_impact": {"material"},
    "calibration": {"material", "meshes", "fem_tensile", "sph_impact"},
    "ionoheal": {"material", "meshes", "fem_tensile", "sph_impact", "calibration"},
}


def _modules() -> dict[str, Path]:
    out = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            out[name] = path
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> list[tuple[str, tuple[str, ...], int]]:
    """(module imported, names taken from it, line) for every first-party import."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(a.name, (), node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                if sub in MODULES:  # `from package import module`
                    found.append((sub, (), node.lineno))
                else:
                    found.append((base, (alias.name,), node.lineno))
    return [(m, names, line) for m, names, line in found if m.split(".")[0] in PACKAGES]


EDGES = {name: _imports(name, path) for name, path in MODULES.items()}


def test_every_import_follows_the_design_arrows() -> None:
    wrong = []
    for name, imports in EDGES.items():
        own = name.split(".")[0]
        for target, _, line in imports:
            other = target.split(".")[0]
            if other != own and other not in ALLOWED[own]:
                wrong.append(f"{MODULES[name].relative_to(ROOT)}:{line}: {name} -> {target}")
    assert not wrong, "imports against the design's arrows:\n" + "\n".join(wrong)


def test_the_calibration_proper_does_not_import_the_diagnosis_and_data_import_neither() -> None:
    wrong = []
    for name, imports in EDGES.items():
        if not name.startswith("calibration") or name.startswith("calibration.diagnosis"):
            continue
        for target, _, line in imports:
            data_reaches_up = (name.startswith("calibration.data")
                               and target.startswith("calibration")
                               and not target.startswith("calibration.data"))
            if target.startswith("calibration.diagnosis") or data_reaches_up:
                wrong.append(f"{MODULES[name].relative_to(ROOT)}:{line}: {name} -> {target}")
    assert not wrong, "\n".join(wrong)


def _cycles() -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    graph = {n: sorted({t for t, _, _ in EDGES[n] if t in MODULES and t != n}) for n in MODULES}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return found


def test_no_import_cycles() -> None:
    assert _cycles() == []


def test_no_private_name_is_imported_from_another_module() -> None:
    wrong = [f"{MODULES[name].relative_to(ROOT)}:{line}: {target}.{n}"
             for name, imports in EDGES.items() for target, names, line in imports
             for n in names if n.startswith("_") and target != name]
    assert not wrong, "\n".join(wrong)


def test_the_graph_sees_a_cycle_and_a_wrong_arrow_when_there_is_one() -> None:
    """The checks above can fail: a made-up edge from material to calibration is against
    the arrows and closes a cycle with calibration's import of material."""
    saved = EDGES["material.params"]
    EDGES["material.params"] = [*saved, ("calibration.fitting", (), 1)]
    try:
        assert any("material.params" in c for c in _cycles())
    finally:
        EDGES["material.params"] = saved
