"""Compare two output folders of `python -m bindings.sweep` (or any run) file by file, bit for bit,
except the JSON keys that hold wall times; exit 0 when they agree, 1 when any file differs.

    python scripts/compare_outputs.py OLD_DIR NEW_DIR

For a change that must not alter results: run the main job before and after it into two folders
and compare them.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

# the JSON keys whose values are wall-clock times, not results
WALL_KEYS = frozenset({"seconds", "wall_s", "simulate_and_sample_wall_s", "compute_wall_s"})


def without_wall_times(obj):
    """``obj`` (parsed JSON) with every WALL_KEYS entry removed, at any depth."""
    if isinstance(obj, dict):
        return {k: without_wall_times(v) for k, v in obj.items() if k not in WALL_KEYS}
    if isinstance(obj, list):
        return [without_wall_times(v) for v in obj]
    return obj


def differences(a: Path, b: Path) -> list[str]:
    """One line per file that is in one folder only or whose contents differ."""
    fa = {p.relative_to(a) for p in a.rglob("*") if p.is_file()}
    fb = {p.relative_to(b) for p in b.rglob("*") if p.is_file()}
    out = [f"only in {a}: {f}" for f in sorted(fa - fb)] + [f"only in {b}: {f}" for f in sorted(fb - fa)]
    for f in sorted(fa & fb):
        x, y = (a / f).read_bytes(), (b / f).read_bytes()
        if x == y:
            continue
        if f.suffix == ".json":
            try:
                if without_wall_times(json.loads(x)) == without_wall_times(json.loads(y)):
                    continue
            except ValueError:
                pass
        out.append(f"differs: {f}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python scripts/compare_outputs.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("old", type=Path, help="an output folder")
    ap.add_argument("new", type=Path, help="the output folder to compare with it")
    args = ap.parse_args(argv)
    for name in ("old", "new"):
        if not getattr(args, name).is_dir():
            ap.error(f"{name}: {getattr(args, name)} is not a folder")
    bad = differences(args.old, args.new)
    for line in bad:
        print(line)
    n = sum(1 for p in args.old.rglob("*") if p.is_file())
    print(f"{n} files in {args.old}, {len(bad)} differences")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
