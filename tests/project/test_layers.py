"""The house's shape: every module says what it is, no module imports itself round a circle, no
layer of bindings imports one above it, and the core loads with numpy and cffi alone (the URDF
reader and the tree table with numpy alone).

Imports are read from the sources (every ``import`` and ``from`` statement, at any depth of the
code, type-checking blocks too), so an import made late inside a function counts as much as one
at the top."""
from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("bindings", "codegen")

# bindings' layers: a module of a layer imports only from its own layer and the ones listed for it
# (codegen is below all of them: the descriptions the models are made from)
LAYERS = {
    "core": {"codegen"},
    "cli": {"core"},
    "humanoid": {"core", "cli", "codegen"},
    "figures": {"core", "cli", "humanoid", "codegen"},
    "runner": {"cli"},
    "sweep": {"core", "cli", "humanoid", "figures", "runner", "codegen"},
    # the commands on top, python -m bindings.walk and python -m bindings.walk_search
    "walk": {"core", "cli", "humanoid", "figures", "codegen"},
    "walk_search": {"core", "cli", "humanoid", "codegen"},
}


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(f.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = f
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> set[str]:
    """The project modules ``name`` imports (the module itself when a name is imported from it)."""
    tree = ast.parse(path.read_text(), str(path))
    is_pkg = path.name == "__init__.py"
    base = name.split(".") if is_pkg else name.split(".")[:-1]
    # the module's own packages are initialised before it: importing them is no edge
    own = {".".join(name.split(".")[:i]) for i in range(1, len(name.split(".")) + 1)}
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):  # import a.b.c imports a, a.b and a.b.c
            targets = [".".join(a.name.split(".")[:i]) for a in node.names for i in range(1, a.name.count(".") + 2)]
        elif isinstance(node, ast.ImportFrom):  # from m import x: the module m.x, else m
            if node.level:
                mod = ".".join(base[:len(base) - node.level + 1] + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            targets = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in MODULES else mod for a in node.names]
        else:
            continue
        found.update(t for t in targets if t in MODULES and t not in own)
    return found


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _cycle(graph: dict) -> list | None:
    """A cycle of ``graph`` (node -> successors) as a list of nodes, or None."""
    state, stack = {}, []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state:
                c = visit(m)
                if c:
                    return c
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state:
            c = visit(n)
            if c:
                return c
    return None


def _layer(mod: str) -> str | None:
    parts = mod.split(".")
    if parts[0] == "codegen":
        return "codegen"
    return parts[1] if len(parts) > 1 else None


def test_the_import_reader_and_the_cycle_finder_see_what_is_there():
    assert {"bindings.core.arrays", "bindings.core.gradient"} <= GRAPH["bindings.core.model"]
    assert "bindings.figures.walk" in GRAPH["bindings.sweep.walking"]  # a from-import of a name
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) is None


def test_no_module_imports_round_a_circle():
    assert _cycle(GRAPH) is None, f"an import circle: {' -> '.join(_cycle(GRAPH))}"


def test_no_layer_imports_one_above_it():
    bad = []
    for mod, deps in GRAPH.items():
        layer = _layer(mod)
        if layer is None or layer == "codegen":
            continue
        assert layer in LAYERS, f"{mod}: bindings/{layer} is a layer this test does not know: add it to LAYERS"
        for d in deps:
            dl = _layer(d)
            if dl is not None and dl != layer and dl not in LAYERS[layer]:
                bad.append(f"{mod} imports {d} ({dl} is not below {layer})")
    assert not bad, "\n".join(bad)
    packages = {}
    for mod, deps in GRAPH.items():
        packages.setdefault(_layer(mod), set()).update(_layer(d) for d in deps if _layer(d) != _layer(mod))
    packages.pop(None, None)
    assert _cycle(packages) is None, f"layers import each other: {' -> '.join(_cycle(packages))}"


def test_codegen_knows_nothing_of_the_bindings():
    bad = [f"{m} imports {d}" for m, deps in GRAPH.items() if m.startswith("codegen") for d in deps
           if d.startswith("bindings")]
    assert not bad, bad


@pytest.mark.parametrize("name", sorted(MODULES))
def test_every_module_says_what_it_is(name):
    doc = ast.get_docstring(ast.parse(MODULES[name].read_text()))
    assert doc and doc.strip(), f"{MODULES[name].relative_to(ROOT)}: no docstring saying what it is"


def _loaded_after(code: str) -> set[str]:
    out = subprocess.run([sys.executable, "-c", code + "; import sys; print(' '.join(sorted(sys.modules)))"],
                         capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    return {m.split(".")[0] for m in out.stdout.split()}


HEAVY = {"casadi", "matplotlib", "tqdm", "dask", "distributed", "pyarrow", "pinocchio", "mujoco", "sympy"}


def test_the_core_loads_with_numpy_and_cffi_alone():
    loaded = _loaded_after("import bindings, bindings.core")
    assert not loaded & HEAVY, f"import bindings loads {sorted(loaded & HEAVY)}"


def test_the_urdf_reader_and_the_tree_table_load_without_casadi():
    loaded = _loaded_after("import codegen.urdf_read, codegen.robot, codegen.tree")
    assert not loaded & HEAVY, f"the reader and the tree table load {sorted(loaded & HEAVY)}"
