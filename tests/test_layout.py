"""The package's layout rules (docs/architecture.md), read from the code's
imports with ``ast``: imports point down the layers, no two modules import
each other (directly or round a circle, at module level or inside a
function), no module imports another's private names, and a module over
600 lines says at its top why it is one module."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "pkmcli"

#: Layers from the bottom: a module imports only its own layer or lower ones.
LAYERS = (
    ("pkmcli.errors", "pkmcli.limits"),
    ("pkmcli.fem", "pkmcli.schema"),
    ("pkmcli.fea", "pkmcli.io"),
    ("pkmcli.model",),
    ("pkmcli.engine",),
    ("pkmcli.robot",),
    ("pkmcli.studies", "pkmcli.plot"),
    ("pkmcli.cli",),
    ("pkmcli.__main__",),
)
#: Lines above which a module states why it is one module ("Why one module:").
LONG_MODULE = 600


def _modules() -> dict[str, Path]:
    found = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        found[name] = path
    return found


MODULES = _modules()


def _imports(name: str, path: Path) -> list[tuple[str, str | None, int]]:
    """(module imported, name taken from it or None, line) of every import
    in ``path``, wherever it stands."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(a.name, None, node.lineno) for a in node.names if a.name.startswith("pkmcli")]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1] + ([base] if base else []))
            if not base.startswith("pkmcli"):
                continue
            for a in node.names:
                sub = f"{base}.{a.name}"
                found.append((sub, None, node.lineno) if sub in MODULES else (base, a.name, node.lineno))
    return found


def _target(module: str) -> str:
    while module not in MODULES:
        module = module.rpartition(".")[0]
    return module


def _layer(module: str) -> int:
    for rank, tops in enumerate(LAYERS):
        if any(module == t or module.startswith(t + ".") for t in tops):
            return rank
    raise AssertionError(f"{module} is in no layer of LAYERS")


EDGES = {m: {(_target(t), n, line) for t, n, line in _imports(m, p)} - {(m, None, 0)} for m, p in MODULES.items()}


def test_imports_point_down_the_layers():
    upward = [f"{m}:{line} imports {t}" for m, edges in EDGES.items() if m != "pkmcli"
              for t, _, line in edges if t != "pkmcli" and _layer(t) > _layer(m)]
    assert not upward, upward


def test_no_import_cycles():
    graph = {m: {t for t, _, _ in edges if t != m} for m, edges in EDGES.items()}
    index, low, stack, on, cycles = {}, {}, [], set(), []

    def visit(v):  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v), on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    assert not cycles, cycles


def test_no_private_names_of_other_modules():
    private = [f"{m}:{line} takes {n} from {t}" for m, edges in EDGES.items()
               for t, n, line in edges if n and n.startswith("_") and not n.startswith("__") and t != m]
    assert not private, private


@pytest.mark.parametrize("module", sorted(MODULES))
def test_long_modules_say_why(module):
    text = MODULES[module].read_text(encoding="utf-8")
    if text.count("\n") > LONG_MODULE:
        doc = ast.get_docstring(ast.parse(text)) or ""
        assert "Why one module:" in doc, f"{module}: {text.count(chr(10))} lines"
