"""The chunked study store: a study folder that holds its results as Parquet chunks, resumable.

    DIR/manifest.json            the study's inputs, the code version, every chunk's key, inputs,
                                 row count and the SHA-256 of its file; failed chunks with the error
    DIR/chunks/<key>.parquet     one file per finished chunk, written atomically (a temporary name
                                 renamed into place), so a file that exists is complete
    DIR/.drm-run.json            the folder marker (bindings.cli.output.MARKER): ``"complete": false``
                                 while chunks are missing

A chunk's key is ``<study>-<index>-<hash>``, the hash taken over the study's inputs, the code
version (code_version()) and the chunk's own inputs: the same inputs and code give the same keys,
so a re-run finds the finished chunks by name and computes only the missing ones. A folder whose
manifest was written for other inputs (or another code version) is replaced by a fresh store, or
refused under ``--resume``. The derived files (grid.csv, summary.json, the figures) are written
at the end from the chunks, in chunk order; they do not depend on which process computed a chunk
or when.
"""
from __future__ import annotations

import functools
import hashlib
import io
import json
import os
import math
import shutil
import time
from pathlib import Path

from ..cli import output

MANIFEST = "manifest.json"
CHUNKS = "chunks"
MANIFEST_EVERY_S = 1.0
FORMAT = 1  # the store's own layout version, part of every key


class StoreError(ValueError):
    """A study folder that cannot be used as this study's store (the message says why)."""


@functools.lru_cache(maxsize=None)
def code_version() -> str:
    """SHA-256 (first 16 hex digits) of what computes a chunk: every Python source of ``bindings``
    and the compiled extensions. Every worker computes its own and a chunk run by a worker whose
    code differs from the client's fails, saying so."""
    root = Path(__file__).resolve().parents[1]
    files = sorted(list(root.rglob("*.py")) + list((root / "core").glob("_*.so")))
    h = hashlib.sha256()
    for f in files:
        h.update(str(f.relative_to(root)).encode() + b"\0")
        h.update(f.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]


def digest(obj) -> str:
    """SHA-256 of ``obj`` as canonical JSON."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def study_key(study: str, inputs: dict, version: str) -> str:
    return digest({"format": FORMAT, "study": study, "inputs": inputs, "version": version})[:24]


def chunk_key(study: str, skey: str, index: int, inputs: dict) -> str:
    return f"{study}-{index:06d}-{digest({'study': skey, 'index': index, 'inputs': inputs})[:16]}"


def table_bytes(table) -> bytes:
    """A pyarrow Table as Parquet bytes: deterministic for one pyarrow version (the same table, the
    same bytes; the manifest's hashes compare runs); plain encoding (no dictionary), snappy."""
    import pyarrow.parquet as pq
    buf = io.BytesIO()
    pq.write_table(table, buf, use_dictionary=False)  # float columns: no dictionary pages to build, smaller too
    return buf.getvalue()


def read_table(path: Path):
    import pyarrow.parquet as pq
    return pq.read_table(path)


class Store:
    """One study's store in ``folder`` (see the module's docstring). ``chunks``: [(key, inputs)]
    in the study's order."""

    def __init__(self, folder, kind: str, study: str, inputs: dict, chunks: list, version: str | None = None):
        self.folder = Path(folder)
        self.kind = kind
        self.study = study
        self.inputs = inputs
        self.version = version or code_version()
        self.key = study_key(study, inputs, self.version)
        self.chunks = list(chunks)
        self.index = {k: i for i, (k, _) in enumerate(self.chunks)}
        self.done: dict = {}     # key -> {"sha256", "rows"}
        self.failed: dict = {}   # key -> error text
        self.resumed = 0
        self._written = -math.inf

    # -- opening -----------------------------------------------------------------------------------
    def _read_manifest(self):
        try:
            return json.loads((self.folder / MANIFEST).read_text())
        except (OSError, ValueError):
            return None

    def open(self, resume: bool = False) -> int:
        """Make the folder this study's store, keeping the finished chunks of the same inputs;
        returns how many were found. ``resume``: StoreError unless the folder holds a store of
        exactly these inputs (a client killed mid-run is resumed, never silently restarted)."""
        man = self._read_manifest()
        same = isinstance(man, dict) and man.get("study_key") == self.key
        if resume and not same:
            if man is None:
                raise StoreError(f"--resume: {self.folder} holds no study store (no {MANIFEST}): nothing to resume")
            raise StoreError(f"--resume: {self.folder} holds a run of other inputs or another code version "
                             f"(study key {man.get('study_key')}, this run's {self.key}): run without --resume "
                             "to replace it")
        if not same and self.folder.exists():
            # a previous output of this kind of run (bindings.cli.output.check_out_folder said so): replaced
            aside = self.folder.parent / f".{self.folder.name}.old-{os.getpid()}-store"
            os.rename(self.folder, aside)
            shutil.rmtree(aside, ignore_errors=True)
        (self.folder / CHUNKS).mkdir(parents=True, exist_ok=True)
        for tmp in (self.folder / CHUNKS).glob(".*.tmp"):  # a write cut short by a killed client
            tmp.unlink(missing_ok=True)
        if same:
            for key, _inputs in self.chunks:
                f = self.folder / CHUNKS / f"{key}.parquet"
                if f.is_file():
                    data = f.read_bytes()
                    entry = (man.get("chunks") or {}).get(key) or {}
                    sha = hashlib.sha256(data).hexdigest()
                    if entry.get("sha256") not in (None, sha):
                        continue  # a file that is not what the manifest recorded: computed again
                    try:
                        rows = read_table(f).num_rows
                    except Exception:  # an unreadable file: computed again
                        continue
                    self.done[key] = {"sha256": sha, "rows": rows}
        self.resumed = len(self.done)
        output.write_json(self.folder / output.MARKER, {"kind": self.kind, "complete": False, "store": True})
        self.write_manifest()
        return self.resumed

    def missing(self) -> list:
        return [(k, inp) for k, inp in self.chunks if k not in self.done]

    # -- writing -----------------------------------------------------------------------------------
    def add(self, key: str, table) -> None:
        """Write one finished chunk (atomically) and record it; a chunk already written is not
        written again (Dask may deliver a recomputed task's result once more: the same bytes)."""
        if key in self.done:
            return
        data = table_bytes(table)
        output.atomic_write(self.folder / CHUNKS / f"{key}.parquet", lambda fh: fh.write(data))
        self.done[key] = {"sha256": hashlib.sha256(data).hexdigest(), "rows": table.num_rows}
        self.failed.pop(key, None)
        # the manifest is rewritten at most once a second (it grows with the chunks); a chunk file
        # it does not list yet is still found by its key on resume
        now = time.monotonic()
        if now - self._written >= MANIFEST_EVERY_S:
            self.write_manifest()

    def fail(self, key: str, error: str) -> None:
        self.failed[key] = error
        self.write_manifest()

    def write_manifest(self, complete: bool = False, extra: dict | None = None) -> None:
        man = {"kind": self.kind, "study": self.study, "study_key": self.key, "code_version": self.version,
               "format": FORMAT, "inputs": self.inputs, "complete": complete,
               "chunk_count": len(self.chunks), "chunks_done": len(self.done),
               "chunks": {k: dict(self.done[k], index=self.index[k], inputs=inp)
                          for k, inp in self.chunks if k in self.done},
               "failed": {k: {"index": self.index[k], "inputs": self.chunks[self.index[k]][1], "error": e}
                          for k, e in sorted(self.failed.items())}}
        if extra:
            man.update(extra)
        output.write_json(self.folder / MANIFEST, man)
        self._written = time.monotonic()

    def tables(self) -> list:
        """Every chunk's table, in the study's chunk order (all must be done)."""
        out = []
        for k, _ in self.chunks:
            f = self.folder / CHUNKS / f"{k}.parquet"
            if not f.is_file():
                raise StoreError(f"the chunk {k} recorded as done is not in {self.folder / CHUNKS} (removed during "
                                 "the run?): run the same command again to compute it")
            out.append(read_table(f))
        return out

    def finish(self, files: list, extra: dict | None = None) -> None:
        """The derived files are written: the manifest and the marker say the store is complete."""
        self.write_manifest(complete=True, extra=extra)
        listed = sorted(set(files) | {MANIFEST} | {f"{CHUNKS}/{k}.parquet" for k, _ in self.chunks})
        output.write_json(self.folder / output.MARKER, {"kind": self.kind, "complete": True, "store": True, "files": listed})
