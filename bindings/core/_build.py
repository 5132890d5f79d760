"""cffi API-mode, out-of-line build of ``bindings.core._drm``: the runtime plus every generated model.

The cdef is read from the real headers (the part between ``cffi-begin`` and ``cffi-end``
markers), never copied by hand. setup.py names this file in ``cffi_modules``.
"""
from __future__ import annotations

import re
from pathlib import Path

from cffi import FFI

ROOT = Path(__file__).resolve().parents[2]
RUNTIME = ROOT / "runtime"
GENERATED = ROOT / "generated"

_DEFINE = re.compile(r"^\s*#define\s+\w+\s+-?\d+\s*$")


def cdef_of(header: Path) -> str:
    text = header.read_text()
    try:
        block = text.split("/* cffi-begin */", 1)[1].split("/* cffi-end */", 1)[0]
    except IndexError as exc:
        raise RuntimeError(f"{header}: no cffi-begin/cffi-end block") from exc
    # cffi parses declarations only; integer #defines it understands, other directives it does not
    keep = [line for line in block.splitlines() if not line.lstrip().startswith("#") or _DEFINE.match(line)]
    return "\n".join(keep) + "\n"


def model_dirs() -> list[Path]:
    return sorted(p.parent for p in GENERATED.glob("*/manifest.json"))


def make_builder() -> FFI:
    models = model_dirs()
    if not models:
        raise RuntimeError(f"no generated models under {GENERATED}: run `make codegen`")
    ffi = FFI()
    # every public header's block, each after the headers whose types it uses
    runtime_headers = ["status.h", "drm_model.h", "linalg.h", "measures.h", "map.h", "gradient.h", "climb.h",
                       "tree.h", "walker.h"]
    text = "".join(cdef_of(RUNTIME / h) for h in runtime_headers)
    headers = []
    for d in models:
        headers.append(f"{d.name}_model.h")
        if (d / f"{d.name}_walker.h").exists():
            headers.append(f"{d.name}_walker.h")
    for d in models:
        for hname in headers:
            if (d / hname).exists():
                text += cdef_of(d / hname)
    ffi.cdef(text)
    includes = "\n".join(['#include "drm.h"', '#include "walker.h"'] + [f'#include "{h}"' for h in headers])
    sources = sorted(str(p.relative_to(ROOT)) for p in RUNTIME.glob("*.c"))
    for d in models:
        sources += sorted(str(p.relative_to(ROOT)) for p in d.glob("*.c"))
    # what the build reads besides the sources: a change rebuilds the extension, and setuptools
    # puts these in the sdist (as it does the sources), so a wheel can be built from the sdist
    depends = sorted(str(p.relative_to(ROOT)) for p in RUNTIME.glob("*.h"))
    for d in models:
        depends += sorted(str(p.relative_to(ROOT)) for p in [*d.glob("*.h"), d / "manifest.json"])
    ffi.set_source(
        "bindings.core._drm",
        includes,
        sources=sources,
        depends=depends,
        include_dirs=[str(RUNTIME.relative_to(ROOT))] + [str(d.relative_to(ROOT)) for d in models],
        # CasADi's emitted kernels leave iw, w and mem unused
        extra_compile_args=["-std=c99", "-O2", "-Wno-unused-parameter"],
    )
    return ffi


ffibuilder = make_builder()

if __name__ == "__main__":
    ffibuilder.compile(verbose=True)
