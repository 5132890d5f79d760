"""The optional dependencies by the extra that installs them (pyproject.toml), and the one line a
command prints when one is missing."""
from __future__ import annotations

import importlib.util
import sys

# extra -> the modules it provides (each extra's packages in pyproject.toml)
EXTRAS = {
    "codegen": ("casadi",),
    "studies": ("matplotlib", "tqdm"),
    "cluster": ("dask", "distributed", "pyarrow"),
}
EXIT_MISSING = 2


def missing(extra: str) -> list[str]:
    """The modules of ``extra`` that cannot be imported here."""
    return [m for m in EXTRAS[extra] if importlib.util.find_spec(m) is None]


def message(extra: str, what: str = "") -> str:
    """The line that says ``what`` (the whole command if empty) needs ``extra`` and how to install
    it; '' if nothing of it is missing."""
    gone = missing(extra)
    if not gone:
        return ""
    return (f"{what + ' ' if what else ''}needs the {extra} extra ({', '.join(gone)} missing): "
            f"pip install 'drm-kernels[{extra}]'")


def require(extra: str, prog: str, what: str = "") -> int:
    """0 if ``extra`` is installed; else its one line on stderr (``prog: error: ...``) and exit
    status 2."""
    msg = message(extra, what)
    if not msg:
        return 0
    print(f"{prog}: error: {msg}", file=sys.stderr)
    return EXIT_MISSING
