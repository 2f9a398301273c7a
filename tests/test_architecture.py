"""The layout of docs/architecture.md, checked on the source: no import circles, and each layer
imports only the layers below it.

Every ``import`` and ``from ... import`` statement counts, at module level or inside a function
(a lazy import is still a dependency).  The layers, lowest first:

* core: ``bridgevib`` modules shared by both engines (errors, units, results, io, surface,
  sections, comfort, stepping, schema, plotting, the shared kernels);
* engines: ``bridgevib.continuous`` and ``bridgevib.plate`` (each may use the core and itself);
* the case layer: ``bridgevib.case`` (one entry point for both engines' case files);
* ``sweeps`` (plans, execution, storage: uses the core and the case layer);
* ``bridgevib.reproduction`` (the report's tables, run through the public sweep API);
* the command lines and the package's flat API (``bridgevib.cli``, ``bridgevib.bench``,
  ``bridgevib.__init__``, ``bridgevib.__main__``).

A name with a leading underscore is private to its module: no other module imports it (a
private module such as ``bridgevib._version`` or ``_kernels`` is imported by its name, and
dunders such as ``__version__`` are public).
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("bridgevib", "sweeps")


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for p in (ROOT / pkg).rglob("*.py"):
            parts = list(p.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = p
    return out


MODULES = _modules()


def _resolve(name: str) -> str | None:
    """The module of ours that ``name`` (a module or a name in one) refers to."""
    while name:
        if name in MODULES:
            return name
        name = name.rpartition(".")[0]
    return None


def _imports(mod: str, path: Path) -> set[str]:
    is_pkg = path.name == "__init__.py"
    here = mod if is_pkg else mod.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            for a in node.names:
                r = _resolve(a.name)
                if r:
                    out.add(r)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here
                for _ in range(node.level - 1):
                    base = base.rpartition(".")[0]
                base = f"{base}.{node.module}" if node.module else base
            else:
                base = node.module or ""
            for a in node.names:
                r = _resolve(f"{base}.{a.name}") if f"{base}.{a.name}" in MODULES else _resolve(base)
                if r:
                    out.add(r)
    out.discard(mod)
    return out


GRAPH = {m: _imports(m, p) for m, p in MODULES.items()}


def _layer(mod: str) -> int:
    if mod.startswith(("bridgevib.continuous", "bridgevib.plate")):
        return 1
    if mod == "bridgevib.case":
        return 2
    if mod.startswith("sweeps"):
        return 3 if mod not in ("sweeps.cli", "sweeps.__main__") else 5
    if mod.startswith("bridgevib.reproduction"):
        return 4
    if mod in ("bridgevib", "bridgevib.cli", "bridgevib.bench", "bridgevib.__main__"):
        return 5
    return 0


def _cycles() -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in GRAPH[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(GRAPH):
        if v not in index:
            visit(v)
    return out


def test_the_graph_sees_the_imports_it_should():
    # a check that sees nothing cannot fail: the graph has the edges we know of
    assert "bridgevib.errors" in GRAPH["bridgevib.continuous.beam"]
    assert "bridgevib.continuous.case" in GRAPH["bridgevib.case"]  # a lazy import
    assert "sweeps" in GRAPH["bridgevib.reproduction.common"]
    assert len(MODULES) > 40


def test_no_import_circles():
    assert _cycles() == []


def test_each_layer_imports_only_the_layers_below():
    bad = []
    for m, deps in GRAPH.items():
        for d in deps:
            lm, ld = _layer(m), _layer(d)
            if ld > lm:
                bad.append(f"{m} (layer {lm}) imports {d} (layer {ld})")
            if lm == 1 and ld == 1 and m.split(".")[1] != d.split(".")[1]:
                bad.append(f"{m} imports the other engine's {d}")
    assert bad == []


def test_the_engines_import_neither_sweeps_nor_the_reproduction():
    for m, deps in GRAPH.items():
        if _layer(m) <= 2:
            assert not any(d.startswith(("sweeps", "bridgevib.reproduction")) for d in deps), m


def _private_imports(modules: dict | None = None) -> list[tuple[str, str, str]]:
    """(module, the module it imports from, the private name) for every ``from M import _x``
    of a name (not a module) defined in another module of ours (of ``modules``, name -> path:
    the project's by default)."""
    out = []
    for mod, path in (modules or MODULES).items():
        here = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, ast.ImportFrom):
                continue
            base = node.module or ""
            if node.level:
                base = here
                for _ in range(node.level - 1):
                    base = base.rpartition(".")[0]
                base = f"{base}.{node.module}" if node.module else base
            target = _resolve(base)
            if target is None or target == mod:
                continue
            for a in node.names:
                private = a.name.startswith("_") and not a.name.startswith("__")
                if private and f"{base}.{a.name}" not in MODULES:
                    out.append((mod, target, a.name))
    return out


def test_the_private_import_check_sees_what_it_should(tmp_path):
    # a check that sees nothing cannot fail: a module of ours that imports private names of two
    # others (one relatively) is found, and its public and module imports are not
    src = tmp_path / "probe.py"
    src.write_text(
        "from bridgevib.cli import _engine_kernels, main\n"
        "from .bridge import _GIRDER_PROBE\n"
        "from bridgevib import _kernels\n"
    )
    found = _private_imports({"bridgevib.plate.probe": src})
    assert sorted(found) == [
        ("bridgevib.plate.probe", "bridgevib.cli", "_engine_kernels"),
        ("bridgevib.plate.probe", "bridgevib.plate.bridge", "_GIRDER_PROBE"),
    ]


def test_no_module_imports_another_modules_private_names():
    assert _private_imports() == []
