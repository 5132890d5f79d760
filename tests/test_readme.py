"""The README's promises that a test can hold it to: its C example compiles warning-free against
the runtime and the generated model and prints what the README says; its commands exist."""
from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from bindings import Model

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def _c_example() -> str:
    m = re.search(r"<!-- c-example -->\s*```c\n(.*?)```", README, re.S)
    assert m, "README.md has no C example after <!-- c-example -->"
    return m.group(1)


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
def test_readme_c_example_compiles_and_runs(tmp_path):
    src = tmp_path / "example.c"
    src.write_text(_c_example())
    assert len([line for line in _c_example().splitlines() if line.strip()]) <= 25
    gen = ROOT / "generated" / "manipulator"
    objs = []
    for i, c in enumerate(sorted((ROOT / "runtime").glob("*.c")) + sorted(gen.glob("*.c"))):
        o = tmp_path / f"{i}.o"
        flags = ["-Wno-unused-parameter"] if c.parent == gen else []
        subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", *flags, "-I", str(ROOT / "runtime"),
                        "-I", str(gen), "-c", str(c), "-o", str(o)], check=True)
        objs.append(str(o))
    exe = tmp_path / "example"
    subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-I", str(ROOT / "runtime"),
                    "-I", str(gen), str(src), *objs, "-lm", "-o", str(exe)], check=True)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
    # the same number through the Python binding of the same kernel
    M = Model("manipulator").mass_matrix(np.array([0.3, -0.7, 1.1, 0.4]))
    assert f"ok: M[0][0] = {M[0, 0]:.6f}" in out
    assert f"ok: M[0][0] = {M[0, 0]:.6f}" in README


def test_readme_names_the_two_commands():
    assert "make sweep" in README and "make test" in README
    ci = (ROOT / ".ci" / "run").read_text()
    assert "make test" in ci
