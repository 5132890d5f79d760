"""The two extensions are declared here: setuptools reads ``cffi_modules`` only from setup().

- ``bindings.core._drm`` (cffi, API mode, out of line; bindings/core/_build.py): the runtime and
  every generated model, the general path of bindings.core.
- ``bindings.core._fastcall`` (bindings/core/_fastcall.c, CPython's C API): the compiled single
  calls of bindings.core, with their own copy of the runtime's sources (not the generated models: a model's
  table reaches it as an address).

Both are built against the stable ABI (cffi sets ``py_limited_api`` and defines ``Py_LIMITED_API``;
_fastcall.c defines Py_LIMITED_API 0x030B0000, 3.11: Py_buffer's first stable version), so one
wheel serves every CPython from ``requires-python``'s floor on: the wheel's tag says so
(cp311-abi3). tests/project/test_packaging.py checks that this tag, the C file's Py_LIMITED_API and
``requires-python`` name the same version.
"""
import shutil
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_py import build_py

# what bindings.core.folder compiles an out-of-tree model against (its table's layout, and the looped
# kernels' runtime/tree.c), copied into the wheel as bindings/core/_runtime/: an installed package has no
# checkout's runtime/ beside it. The sdist has them (they are the extensions' sources and depends).
LOADER_RUNTIME = ["status.h", "drm_model.h", "tree.h", "tree.c"]


class build_py_with_runtime(build_py):
    def run(self):
        super().run()
        if self.editable_mode:  # an editable install reads runtime/ in the checkout
            return
        out = Path(self.build_lib) / "bindings" / "core" / "_runtime"
        out.mkdir(parents=True, exist_ok=True)
        for name in LOADER_RUNTIME:
            shutil.copyfile(Path("runtime") / name, out / name)

LIMITED_API = "cp311"  # = requires-python's floor (pyproject.toml) = _fastcall.c's Py_LIMITED_API

RUNTIME = sorted(str(p.as_posix()) for p in Path("runtime").glob("*.c"))

setup(
    cffi_modules=["bindings/core/_build.py:ffibuilder"],
    ext_modules=[
        Extension(
            "bindings.core._fastcall",
            sources=["bindings/core/_fastcall.c", *RUNTIME],
            depends=sorted(str(p.as_posix()) for p in Path("runtime").glob("*.h")),
            include_dirs=["runtime"],
            py_limited_api=True,
            extra_compile_args=["-std=c99", "-O2"],
        )
    ],
    cmdclass={"build_py": build_py_with_runtime},
    options={"bdist_wheel": {"py_limited_api": LIMITED_API}},
)
