"""Every public function of the bindings and every Model method has bad-input cases.

The cases live beside each module's other tests, as a ``BAD_INPUTS`` table (name -> Case, the
machinery in tests/support/bad_inputs.py): tests/core/test_linalg.py, test_measures.py,
test_gradient.py, test_model.py. This check finds every such table under tests/, wherever it is,
and holds their union to the API; a function added without cases, or a table lost, fails it."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

import bindings
from bindings import Model

TESTS = Path(__file__).resolve().parents[1]

# types, and a query: no array arguments to mutate
NOT_FUNCTIONS = {"DrmError", "InertiaError", "LoadError", "Ellipsoid", "Model", "available_models", "Gradient", "Climb"}
# covered by tests of their own: the point tests (tests/core/test_model.py), and bad folders, files
# and options (tests/core/test_folder.py, tests/core/test_urdf.py)
METHODS_ELSEWHERE = {"point_index", "load", "from_urdf"}


def case_tables() -> dict[str, dict]:
    """test file (relative to tests/) -> its BAD_INPUTS table, for every test file that has one"""
    tables = {}
    for path in sorted(TESTS.rglob("test_*.py")):
        if "\nBAD_INPUTS = " not in path.read_text():
            continue
        rel = path.relative_to(TESTS)
        name = "_bad_input_tables." + ".".join(rel.with_suffix("").parts)
        mod = sys.modules.get(name)
        if mod is None:
            spec = importlib.util.spec_from_file_location(name, path)
            mod = importlib.util.module_from_spec(spec)
            sys.modules[name] = mod
            spec.loader.exec_module(mod)
        tables[str(rel)] = mod.BAD_INPUTS
    return tables


def uncovered(tables: dict[str, dict]) -> tuple[list, list]:
    """(public functions, Model methods) that no case of the tables covers"""
    covered = {name.split(".")[-1] for table in tables.values() for name in table}
    public = {n for n in bindings.__dict__ if not n.startswith("_") and callable(getattr(bindings, n))}
    methods = {n for n in dir(Model) if not n.startswith("_") and callable(getattr(Model, n))}
    return sorted(public - NOT_FUNCTIONS - covered), sorted(methods - METHODS_ELSEWHERE - covered)


@pytest.mark.bad_input
def test_every_public_function_is_covered():
    tables = case_tables()
    functions, methods = uncovered(tables)
    assert not functions, f"no bad-input cases for {functions}"
    assert not methods, f"no bad-input cases for Model.{methods}"


@pytest.mark.bad_input
def test_the_tables_are_beside_their_modules_tests():
    """the tables are found where they belong, each holding cases (none empty, none lost)"""
    tables = case_tables()
    assert set(tables) >= {"core/test_linalg.py", "core/test_measures.py", "core/test_gradient.py",
                           "core/test_model.py"}, sorted(tables)
    assert all(tables.values()), {k: len(v) for k, v in tables.items()}
    names = [n for t in tables.values() for n in t]
    assert len(names) == len(set(names)), "a case is in two tables"


@pytest.mark.bad_input
def test_the_check_fails_without_a_functions_cases():
    """the check can fail: drop every case of svd, or of Model.jacobian, and it names them"""
    tables = case_tables()
    no_svd = {k: {n: c for n, c in t.items() if n != "svd"} for k, t in tables.items()}
    assert uncovered(no_svd)[0] == ["svd"]
    no_jac = {k: {n: c for n, c in t.items() if n.split(".")[-1] != "jacobian"} for k, t in tables.items()}
    assert uncovered(no_jac)[1] == ["jacobian"]
