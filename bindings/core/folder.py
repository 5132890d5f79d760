"""Out-of-tree models: a folder written by ``python -m codegen --urdf FILE --out DIR`` compiled
into a shared library (once per content, cached) and its ``drm_model`` table handed to the runtime
of the built-in extension (``bindings.core._drm``).

Only the model's two C files are compiled: a ``drm_model`` table carries its kernels as function
pointers, so the extension's ``drm_data_work_size``, ``drm_kernel_eval``, ``drm_reconfiguration_map``
and the rest evaluate a table from any library, as long as it was compiled against the same
runtime/drm_model.h (part of the cache key). The library is built by calling the C compiler
(``$CC``, default ``cc``) and opened with an ABI-mode ``cffi.FFI().dlopen`` (RTLD_LOCAL: two
models never share symbols); its table pointer is then cast to the extension's ``drm_model *``.
cffi's ``set_source`` + ``compile`` would build a second Python extension with a second copy of the
runtime, for no gain.

Cache: ``$DRM_KERNELS_CACHE``, else ``$XDG_CACHE_HOME/drm-kernels``, else ``~/.cache/drm-kernels``;
one file ``<model>-<key>.so`` where key is the SHA-256 of the model's C and headers, drm_model.h,
the compiler's ``--version`` and the flags. Writes are atomic (a temporary file renamed), so
concurrent loads of one model are safe; an interrupted compile kills the compiler's process group
and leaves nothing in the cache, and a cached library that does not open is built again.

A model folder is code, like a Python module: loading it compiles its C and runs it in this
process. Before anything is compiled every file is checked against the SHA-256 that codegen wrote
into manifest.json ("files"), so an edited, unlisted or missing file is refused by name; a folder
is as trustworthy as whoever wrote it and its manifest. A failed compile reports the compiler's
first error line, and of a file outside the folder only its name.
"""
from __future__ import annotations

import hashlib
import json
import os
import re
import shlex
import signal
import subprocess
import tempfile
from pathlib import Path

from cffi import FFI

def _runtime_dir() -> Path:
    """The runtime's headers (and tree.c) that a model is compiled against: bindings/core/_runtime/ in an
    installed wheel (setup.py copies them there), runtime/ of the checkout otherwise."""
    here = Path(__file__).resolve().parent
    checkout = here.parents[1] / "runtime"
    for d in (here / "_runtime", checkout):
        if (d / "drm_model.h").is_file():
            return d
    return checkout  # neither: library() then names the missing file


RUNTIME = _runtime_dir()
# the runtime's flags (bindings/core/_build.py), position-independent for a shared library
CFLAGS = ["-std=c99", "-Wno-unused-parameter", "-fPIC", "-shared"]
DEFAULT_OPT = "-O2"


class LoadError(ValueError):
    """A model folder that cannot be loaded (missing files, a failed compile, a stale table)."""


def cache_dir() -> Path:
    if os.environ.get("DRM_KERNELS_CACHE"):
        return Path(os.environ["DRM_KERNELS_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "drm-kernels"


def _compiler() -> list[str]:
    return shlex.split(os.environ.get("CC") or "cc")


OPTS = ("-O0", "-O1", "-O2", "-O3", "-Os")


def read_manifest(folder: str | os.PathLike) -> tuple[Path, dict]:
    if not isinstance(folder, (str, os.PathLike)):
        raise LoadError(f"folder: expected a path, got {folder!r}")
    d = Path(folder)
    if not d.is_dir():
        raise LoadError(f"{d}: not a folder (write one with python -m codegen --urdf FILE --out {d})")
    try:
        man = json.loads((d / "manifest.json").read_text())
    except FileNotFoundError:
        raise LoadError(f"{d}: no manifest.json (write the folder with python -m codegen --urdf FILE --out {d})") from None
    except json.JSONDecodeError as exc:
        raise LoadError(f"{d}/manifest.json: not JSON ({exc})") from None
    if not isinstance(man, dict) or not isinstance(man.get("model"), str) or not isinstance(man.get("nv"), int):
        raise LoadError(f"{d}/manifest.json: no model name and nv")
    return d, man


def library(folder: str | os.PathLike, opt: str = DEFAULT_OPT) -> tuple[Path, dict, bool]:
    """(path of the compiled library, manifest, whether it was compiled now)."""
    if opt not in OPTS:
        raise LoadError(f"opt: expected one of {OPTS}, got {opt!r}")
    d, man = read_manifest(folder)
    m = man["model"]
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", m):
        raise LoadError(f"{d}/manifest.json: model name {m!r} is not a C identifier")
    sources = [d / f"{m}.c", d / f"{m}_model.c"]
    headers = [d / f"{m}.h", d / f"{m}_model.h", RUNTIME / "drm_model.h", RUNTIME / "status.h"]
    if man.get("kernel_code", "straight") in ("loops", "folded"):
        # looped kernels: the table, the wrappers and the loops themselves (a copy of runtime/tree.c per
        # library; RTLD_LOCAL keeps it to this model); the folded ones' own C besides
        sources += [d / f"{m}_tree.c", d / f"{m}_loops.c", RUNTIME / "tree.c"]
        headers += [d / f"{m}_tree.h", d / f"{m}_loops.h", RUNTIME / "tree.h"]
        if man["kernel_code"] == "folded":
            sources.append(d / f"{m}_folded.c")
            headers.append(d / f"{m}_folded.h")
    elif man.get("kernel_code", "straight") != "straight":
        raise LoadError(f"{d}/manifest.json: unknown kernel_code {man['kernel_code']!r}")
    files = sources + headers
    own = checked_sources(d, man)
    for f in files:
        if f.parent == d and f.name not in own:
            raise LoadError(f"{f}: not listed in {d}/manifest.json (regenerate the folder)")
        if not f.is_file():
            raise LoadError(f"{f}: missing")
    cc = _compiler()
    try:
        version = subprocess.run(cc + ["--version"], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError) as exc:
        raise LoadError(f"C compiler {' '.join(cc)!r} not usable: {exc}") from None
    flags = CFLAGS + [opt]
    h = hashlib.sha256()
    for part in [version, " ".join(cc + flags)] + [f.name for f in files]:
        h.update(part.encode() + b"\0")
    for f in files:
        h.update(own[f.name] if f.parent == d else f.read_bytes())
    cache = cache_dir()
    target = cache / f"{m}-{h.hexdigest()[:24]}.so"
    if target.is_file() and target.stat().st_size > 0:
        return target, man, False
    cache.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{m}-", suffix=".so", dir=cache)
    os.close(fd)
    cmd = cc + flags + ["-I", str(RUNTIME), "-I", str(d), *map(str, sources), "-o", tmp, "-lm"]
    try:
        returncode, stderr = _compile(cmd)
        if returncode != 0:
            raise LoadError(f"{d}: compiling failed: {_first_error(stderr, d)}")
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return target, man, True


def checked_sources(d: Path, man: dict) -> dict[str, bytes]:
    """{name: contents} of every file manifest.json lists ("files": {name: SHA-256}, written by codegen),
    each checked against its hash: a folder's C is code that Model.load compiles and runs, so an
    edited or unlisted file is refused by name before anything is compiled."""
    listed = man.get("files")
    if not isinstance(listed, dict) or not listed:
        raise LoadError(f"{d}/manifest.json: lists no files with their hashes (written by an older codegen: "
                        "regenerate the folder)")
    own = {}
    for name, digest in sorted(listed.items()):
        if not isinstance(name, str) or Path(name).name != name or name in ("", ".", ".."):
            raise LoadError(f"{d}/manifest.json: {name!r} is not a file name of the folder")
        f = d / name
        try:
            data = f.read_bytes()
        except FileNotFoundError:
            raise LoadError(f"{f}: missing") from None
        except OSError as exc:
            raise LoadError(f"{f}: unreadable ({exc.strerror})") from None
        if hashlib.sha256(data).hexdigest() != digest:
            raise LoadError(f"{f}: edited since codegen wrote it (its SHA-256 is not manifest.json's; "
                            "regenerate the folder)")
        own[name] = data
    return own


def _compile(cmd: list[str]) -> tuple[int, str]:
    """(return code, stderr) of the compiler, run in a process group of its own: interrupted (Ctrl-C,
    any exception), the whole group (the driver and cc1, as, ld) is killed and waited for."""
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        _, err = proc.communicate()
    except BaseException:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()
        raise
    return proc.returncode, err


_DIAGNOSTIC = re.compile(r"(?P<file>[^:\n]+):(?P<line>\d+):(?:\d+:)? (?:fatal )?error: ")


def _first_error(stderr: str, d: Path) -> str:
    """The compiler's first error line, if it is in a file of the folder or of the runtime; for a file
    elsewhere only its name and line (never what the compiler quotes of it)."""
    mine = {d.resolve(), RUNTIME.resolve()}
    for line in stderr.splitlines():
        hit = _DIAGNOSTIC.match(line)
        if hit:
            if Path(hit["file"]).resolve().parent in mine:
                return line.strip()
            return f"{hit['file']}:{hit['line']}: an error in a file outside the model folder (not shown)"
    for line in stderr.splitlines():
        if "error" in line:
            return line.strip()[:300]
    return "the compiler gave no error line"


def load_table(folder: str | os.PathLike, ffi, opt: str = DEFAULT_OPT):
    """(the model's ``const drm_model *`` as a cdata of ``ffi``, the opened library to keep
    alive, the manifest)."""
    path, man, _ = library(folder, opt)
    m = man["model"]
    abi = FFI()
    abi.cdef(f"const void *drm_model_{m}_get(void);")
    try:
        lib = abi.dlopen(str(path))
    except OSError:
        # a cached library that does not open (truncated, corrupt): built again, once
        path.unlink(missing_ok=True)
        path, man, _ = library(folder, opt)
        try:
            lib = abi.dlopen(str(path))
        except OSError as exc:
            raise LoadError(f"{folder}: the compiled library does not load ({exc})") from None
    addr = int(abi.cast("uintptr_t", getattr(lib, f"drm_model_{m}_get")()))
    table = ffi.cast("const drm_model *", addr)
    if ffi.string(table.name).decode() != m or table.nv != man["nv"]:
        raise LoadError(f"{folder}: the compiled table does not match manifest.json")
    if ffi.string(table.description_sha256).decode() != man.get("description_sha256"):
        raise LoadError(f"{folder}: the C is stale against manifest.json (regenerate the folder)")
    return table, (abi, lib), man
