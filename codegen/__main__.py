"""``python -m codegen [--out DIR] [MODEL ...]``: write the generated C of every model."""
from __future__ import annotations

import argparse
import sys
import time

from . import emit
from .models import MODELS


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m codegen", description=__doc__)
    ap.add_argument("models", nargs="*", help=f"models to generate (default: all of {sorted(MODELS)})")
    ap.add_argument("--out", default="generated", help="output folder (default: generated)")
    args = ap.parse_args(argv)
    names = args.models or list(MODELS)
    for name in names:
        if name not in MODELS:
            ap.error(f"unknown model {name!r}; choose from {sorted(MODELS)}")
    for name in names:
        t0 = time.perf_counter()
        path = emit.generate(MODELS[name](), args.out)
        print(f"{name}: wrote {path} in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
