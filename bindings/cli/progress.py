"""The progress bar of long work, on stderr (tqdm: the studies extra)."""
from __future__ import annotations

import sys


def progress(total: int, desc: str, unit: str = "it", disable: bool = False):
    """A progress bar on stderr (hidden when stderr is not a terminal and the job is short)."""
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, disable=disable, file=sys.stderr, leave=False,
                mininterval=0.5, dynamic_ncols=True)
