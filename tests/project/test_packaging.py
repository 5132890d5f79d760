"""What the wheel ships, checked without building one (scripts/wheel_smoke.sh builds it, CI runs it).

setuptools' own reading of pyproject.toml gives the list of packages a wheel gets. Every directory
of Python modules under bindings/ and codegen/ must be in it, and every project module that a
documented command (``python -m ...`` in the README, docs/ or the Makefile) runs or imports must
be a shipped file or the cffi extension. Issue 13: ``packages = ["bindings", "codegen"]`` left
bindings/sweep/ out, so only the editable install could run ``python -m bindings.sweep``.
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TOPS = ("bindings", "codegen")  # the project's import packages; nothing else of the checkout ships


def shipped_packages(root: Path) -> set[str]:
    """The packages a wheel built from ``root`` holds, as setuptools expands pyproject.toml."""
    from setuptools.config.pyprojecttoml import read_configuration

    conf = read_configuration(root / "pyproject.toml", expand=True)
    pkgs = conf.get("tool", {}).get("setuptools", {}).get("packages")
    assert pkgs, f"{root / 'pyproject.toml'}: setuptools finds no packages to ship"
    return set(pkgs)


def python_dirs(root: Path, tops=TOPS) -> set[str]:
    """Dotted names of the directories under ``tops`` that hold Python modules."""
    found = set()
    for top in tops:
        for d in [root / top, *(root / top).rglob("*")]:
            rel = d.relative_to(root)
            if not d.is_dir() or any(p == "__pycache__" or p.startswith(".") for p in rel.parts):
                continue
            if any(d.glob("*.py")):
                found.add(".".join(rel.parts))
    return found


def module_file(root: Path, name: str) -> Path | None:
    """The source file of module ``name`` under ``root``: its .py, its package's __init__.py, or
    the directory itself for a namespace package (no __init__.py); None when there is none."""
    base = root.joinpath(*name.split("."))
    for f in (base.with_suffix(".py"), base / "__init__.py"):
        if f.is_file():
            return f
    return base if base.is_dir() else None


def _is_package(f: Path) -> bool:
    return f.name == "__init__.py" or f.is_dir()


def cffi_extensions(root: Path, tops=TOPS) -> set[str]:
    """Modules that a cffi build script under ``tops`` declares (``ffi.set_source("pkg.mod", ...)``)."""
    names = set()
    for top in tops:
        for f in (root / top).rglob("*.py"):
            for node in ast.walk(ast.parse(f.read_text(), str(f))):
                if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                        and node.func.attr == "set_source" and node.args
                        and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
                    names.add(node.args[0].value)
    return names


def _imports(root: Path, name: str, path: Path, tops) -> set[str]:
    """Project modules that module ``name`` (file ``path``) imports, anywhere in its body; and a
    module-level ``STUDIES`` tuple of names, which bindings.sweep imports by name and skips when
    missing (so a study left out of the wheel would vanish without an error)."""
    pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    tree = ast.parse(path.read_text(), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = pkg.split(".")
                base = ".".join(parts[:len(parts) - node.level + 1])
                mod = f"{base}.{node.module}" if node.module else base
            else:
                mod = node.module or ""
            out.add(mod)
            # `from pkg import sub` imports the submodule when there is one (else it is a name in pkg)
            out |= {f"{mod}.{a.name}" for a in node.names if module_file(root, f"{mod}.{a.name}")}
    for node in tree.body:
        if (isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "STUDIES" for t in node.targets)
                and isinstance(node.value, ast.Tuple)):
            out |= {f"{pkg}.{e.value}" for e in node.value.elts if isinstance(e, ast.Constant)}
    return {m for m in out if m.split(".")[0] in tops}


def documented_commands(root: Path, tops=TOPS) -> set[str]:
    """The project modules run as ``python -m MODULE`` in the README, docs/*.md and the Makefile."""
    texts = [root / "README.md", root / "Makefile", *sorted((root / "docs").glob("*.md"))]
    pat = re.compile(r"-m\s+((?:%s)(?:\.\w+)*)" % "|".join(map(re.escape, tops)))
    return {m for f in texts if f.is_file() for m in pat.findall(f.read_text())}


def packaging_problems(root: Path, tops=TOPS) -> list[str]:
    """Everything that would make a wheel of ``root`` lack a module; empty when it ships all."""
    shipped = shipped_packages(root)
    problems = []
    outside = sorted(p for p in shipped if p.split(".")[0] not in tops)
    if outside:
        problems.append(f"packages outside {', '.join(tops)} would ship: {outside}")
    for d in sorted(python_dirs(root, tops) - shipped):
        why = "" if (root.joinpath(*d.split(".")) / "__init__.py").is_file() else " (it has no __init__.py)"
        problems.append(f"{d.replace('.', '/')}/ holds modules but the wheel would not ship package {d}{why}")
    exts = cffi_extensions(root, tops)

    def ships(mod: str) -> bool:
        # a module ships when it exists and every package on its path is shipped
        parts = mod.split(".")
        f = module_file(root, mod)
        if mod in exts:
            return ".".join(parts[:-1]) in shipped
        if f is None:
            return False
        pkgs = [".".join(parts[:i]) for i in range(1, len(parts))]
        if _is_package(f):
            pkgs.append(mod)
        return all(p in shipped for p in pkgs)

    def run_file(mod: str):
        # what `python -m mod` executes: the package's __main__.py, or the module itself
        f = module_file(root, mod)
        if f is not None and _is_package(f):
            main = (f if f.is_dir() else f.parent) / "__main__.py"
            return (f"{mod}.__main__", main) if main.is_file() else (None, None)
        return mod, f

    commands = documented_commands(root, tops)
    todo = []
    for cmd in sorted(commands):
        name, f = run_file(cmd)
        if f is None:
            problems.append(f"`python -m {cmd}` is documented but {cmd} has no module (or __main__.py) to run")
        elif not ships(name):
            problems.append(f"`python -m {cmd}` is documented but the wheel would not ship {name}")
        else:
            todo.append((cmd, name, f))
    seen = {name for _, name, _ in todo}
    while todo:
        cmd, name, f = todo.pop()
        for mod in sorted(_imports(root, name, f, tops) - seen):
            seen.add(mod)
            if not ships(mod):
                where = "no such module" if module_file(root, mod) is None and mod not in exts else "not shipped"
                problems.append(f"`python -m {cmd}` needs {mod} (imported by {name}): {where}")
            elif mod not in exts and module_file(root, mod).is_file():  # a namespace package has no code
                todo.append((cmd, mod, module_file(root, mod)))
    return problems


def test_the_wheel_ships_every_package_and_every_module_a_command_imports():
    problems = packaging_problems(ROOT)
    assert not problems, ("a wheel built from pyproject.toml would lack modules "
                          "([tool.setuptools.packages.find] in pyproject.toml):\n  " + "\n  ".join(problems))


def test_the_documented_commands_are_found():
    # the check above is only as good as the commands it finds: the main job and the walker at least
    found = documented_commands(ROOT)
    assert {"bindings.sweep", "bindings.walk"} <= found, f"documented `python -m` commands found: {sorted(found)}"


def _tree_with_config(tmp_path: Path, setuptools_config: str) -> Path:
    """The real bindings/ and codegen/ (symlinked) under a pyproject.toml whose setuptools table is
    ``setuptools_config``."""
    text = (ROOT / "pyproject.toml").read_text()
    head = re.split(r"^(?:#.*\n)*\[tool\.setuptools", text, maxsplit=1, flags=re.M)[0]
    tail = text[text.index("[tool.pytest"):]
    (tmp_path / "pyproject.toml").write_text(head + setuptools_config + "\n" + tail)
    for name in ("README.md", "Makefile", "docs", *TOPS):
        (tmp_path / name).symlink_to(ROOT / name)
    return tmp_path


def test_the_check_catches_issue_13s_configuration(tmp_path):
    # main's configuration before the fix: an explicit list without the subpackage
    root = _tree_with_config(tmp_path, '[tool.setuptools]\npackages = ["bindings", "codegen"]\n')
    problems = packaging_problems(root)
    assert any("package bindings.sweep" in p for p in problems), problems
    assert any("python -m bindings.sweep" in p for p in problems), problems


def test_the_check_catches_a_study_left_out(tmp_path):
    # a synthetic project: its study module missing, which bindings.sweep would skip without a word
    (tmp_path / "pyproject.toml").write_text(
        '[project]\nname = "x"\nversion = "0"\n[tool.setuptools.packages.find]\ninclude = ["pkg*"]\nnamespaces = false\n')
    (tmp_path / "README.md").write_text("run `python -m pkg.sweep`\n")
    (tmp_path / "pkg" / "sweep").mkdir(parents=True)
    (tmp_path / "pkg" / "__init__.py").write_text("")
    (tmp_path / "pkg" / "sweep" / "__init__.py").write_text("")
    (tmp_path / "pkg" / "sweep" / "__main__.py").write_text('STUDIES = ("one", "two")\n')
    (tmp_path / "pkg" / "sweep" / "one.py").write_text("from .. import helpers\n")
    (tmp_path / "pkg" / "helpers").mkdir()
    (tmp_path / "pkg" / "helpers" / "util.py").write_text("")  # modules, no __init__.py
    problems = packaging_problems(tmp_path, tops=("pkg",))
    assert any("pkg.sweep.two (imported by pkg.sweep.__main__): no such module" in p for p in problems), problems
    assert any("package pkg.helpers (it has no __init__.py)" in p for p in problems), problems
    assert any("needs pkg.helpers (imported by pkg.sweep.one): not shipped" in p for p in problems), problems


def _minor(spec: str) -> int:
    m = re.fullmatch(r"\s*>=\s*3\.(\d+)\s*", spec)
    assert m, f"requires-python {spec!r}: expected the form '>=3.N'"
    return int(m.group(1))


def test_the_wheel_tag_is_abi3_from_requires_pythons_floor():
    try:
        import tomllib
    except ImportError:  # Python 3.10
        tomllib = pytest.importorskip("tomli")
    floor = _minor(tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["requires-python"])
    src = (ROOT / "setup.py").read_text()
    tree = ast.parse(src)
    tag = [n.value.value for n in tree.body if isinstance(n, ast.Assign) and isinstance(n.value, ast.Constant)
           and any(isinstance(t, ast.Name) and t.id == "LIMITED_API" for t in n.targets)]
    assert tag, "setup.py: no LIMITED_API = 'cp3N' (the wheel's abi3 tag)"
    assert re.search(r"""["']py_limited_api["']\s*:\s*LIMITED_API""", src), \
        "setup.py: bdist_wheel's py_limited_api is not LIMITED_API, so the wheel is tagged for one CPython only"
    assert tag[0] == f"cp3{floor}", (f"setup.py tags the wheel {tag[0]}-abi3 but requires-python's floor is "
                                     f"3.{floor}: make them the same version")
    # the compiled single calls are written for that version's limited API: the same version again
    lim = re.search(r"#define\s+Py_LIMITED_API\s+0x03([0-9A-Fa-f]{2})0000", (ROOT / "bindings" / "core" / "_fastcall.c").read_text())
    assert lim, "bindings/core/_fastcall.c: no #define Py_LIMITED_API 0x03NN0000"
    assert int(lim.group(1), 16) == floor, (f"bindings/core/_fastcall.c targets the limited API of 3.{int(lim.group(1), 16)} "
                                            f"but requires-python's floor is 3.{floor}")


def test_the_extension_is_built_for_the_stable_abi():
    # the abi3 tag is only true if the extensions are: cffi builds _drm with py_limited_api, setup.py
    # builds _fastcall with it (and _fastcall.c defines Py_LIMITED_API)
    import bindings.core._drm
    import bindings.core._fastcall

    for mod in (bindings.core._drm, bindings.core._fastcall):
        name = Path(mod.__file__).name
        assert ".abi3." in name, f"{mod.__name__} is {name}, not a stable-ABI (.abi3.so) build"
