"""The chunked study store: a study folder that holds its results as Parquet chunks, resumable.

    DIR/manifest.json            the study's inputs, the code version, every chunk's key, inputs,
                                 row count, file and the SHA-256 of its bytes; failed chunks with the error
    DIR/chunks/<key>.<hash>.parquet
                                 one file per finished chunk, written atomically (a temporary name
                                 renamed into place), so a file that exists is complete; <hash> is
                                 SHA-256 over the chunk's key and its bytes (chunk_hash())
    DIR/.drm-run.json            the folder marker (bindings.cli.output.MARKER): ``"complete": false``
                                 while chunks are missing

A chunk's key is ``<study>-<index>-<hash>``, the hash taken over the study's inputs, the code
version (code_version()) and the chunk's own inputs: the same inputs and code give the same keys,
so a re-run finds the finished chunks by name and computes only the missing ones. A chunk file is
trusted only if its bytes hash, with its key, to the hash in its name: a damaged file, or one
renamed to another chunk's name, is computed again and counted in ``rejected`` (the hash is in the
name, so it holds even when the manifest, rewritten at most once a second, was not). A folder
whose manifest was written for other inputs (or another code version) is replaced by a fresh
store, or refused under ``--resume``. ``open(seed=)`` takes the verified chunks of another store
of the same inputs (a previous complete output, left untouched) as hard links. The derived files
(grid.csv, summary.json, the figures) are written at the end from the chunks, in chunk order; they
do not depend on which process computed a chunk or when.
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


def partial_of(folder) -> Path:
    """Where a chunked run of ``folder`` builds its store until it is complete: a hidden sibling,
    ``.<name>.partial``, with a fixed name so that ``--resume`` finds it."""
    folder = Path(folder)
    return folder.parent / f".{folder.name}.partial"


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


def chunk_hash(key: str, data: bytes) -> str:
    """The hash in a chunk file's name: SHA-256 (first 32 hex digits) over its key and its bytes,
    so that a file's bytes and the chunk it stands for are checked together."""
    return hashlib.sha256(key.encode() + b"\0" + data).hexdigest()[:32]


def chunk_name(key: str, data: bytes) -> str:
    return f"{key}.{chunk_hash(key, data)}.parquet"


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
        self.rejected: list = []  # chunk files whose bytes do not match their name's hash
        self._written = -math.inf

    # -- opening -----------------------------------------------------------------------------------
    def _verified(self, folder: Path, key: str):
        """(file name, {"sha256", "rows", "file"}) of ``key``'s chunk in ``folder/chunks`` whose bytes
        match its name's hash, or None; a file that does not match is recorded in ``rejected``."""
        for f in sorted((folder / CHUNKS).glob(f"{key}.*.parquet")):
            data = f.read_bytes()
            if f.name != chunk_name(key, data):
                self.rejected.append(str(f))
                continue
            try:
                rows = read_table(f).num_rows
            except Exception:  # a file that hashes right and cannot be read: computed again
                self.rejected.append(str(f))
                continue
            return f, {"sha256": hashlib.sha256(data).hexdigest(), "rows": rows, "file": f"{CHUNKS}/{f.name}"}
        return None

    def _same(self, folder: Path) -> tuple[bool, dict | None]:
        try:
            man = json.loads((folder / MANIFEST).read_text())
        except (OSError, ValueError):
            return False, None
        return isinstance(man, dict) and man.get("study_key") == self.key, man

    def open(self, resume: bool = False, seed=None) -> int:
        """Make the folder this study's store, keeping the finished chunks of the same inputs whose
        bytes verify; returns how many were found. ``seed``: another folder (a previous complete
        output) whose verified chunks of the same inputs are taken as hard links (copies where a
        link cannot be made), that folder left as it is. ``resume``: StoreError unless the folder,
        or ``seed``, holds a store of exactly these inputs (a client killed mid-run is resumed,
        never silently restarted)."""
        same, man = self._same(self.folder)
        seed = Path(seed) if seed is not None else None
        seed_same, seed_man = self._same(seed) if seed is not None else (False, None)
        if resume and not (same or seed_same):
            found = man if man is not None else seed_man
            where = self.folder if seed is None else f"{self.folder} or {seed}"
            if found is None:
                raise StoreError(f"--resume: {where} holds no study store (no {MANIFEST}): nothing to resume")
            raise StoreError(f"--resume: {where} holds a run of other inputs or another code version "
                             f"(study key {found.get('study_key')}, this run's {self.key}): run without --resume "
                             "to replace it")
        if not same and self.folder.exists():
            # a store of other inputs, never the previous complete output (that is ``seed``): replaced
            aside = self.folder.parent / f".{self.folder.name}.old-{os.getpid()}-store"
            os.rename(self.folder, aside)
            shutil.rmtree(aside, ignore_errors=True)
        (self.folder / CHUNKS).mkdir(parents=True, exist_ok=True)
        for tmp in (self.folder / CHUNKS).glob(".*.tmp"):  # a write cut short by a killed client
            tmp.unlink(missing_ok=True)
        for key, _inputs in self.chunks:
            got = self._verified(self.folder, key) if same else None
            if got is None and seed_same:
                found = self._verified(seed, key)
                if found is not None:
                    dest = self.folder / CHUNKS / found[0].name
                    try:
                        os.link(found[0], dest)
                    except FileExistsError:
                        pass
                    except OSError:  # another file system, or no hard links: a copy
                        output.atomic_write(dest, lambda fh, src=found[0]: fh.write(src.read_bytes()))
                    got = found
            if got is not None:
                self.done[key] = got[1]
        for f in self.rejected:  # a damaged file of this store: removed (the seed's are left as they are)
            if Path(f).parent == self.folder / CHUNKS:
                Path(f).unlink(missing_ok=True)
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
        name = chunk_name(key, data)
        output.atomic_write(self.folder / CHUNKS / name, lambda fh: fh.write(data))
        self.done[key] = {"sha256": hashlib.sha256(data).hexdigest(), "rows": table.num_rows,
                          "file": f"{CHUNKS}/{name}"}
        self.failed.pop(key, None)
        # the manifest is rewritten at most once a second (it grows with the chunks); a chunk file
        # it does not list yet is still found by its key, and checked by the hash in its name, on resume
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
            f = self.folder / self.done[k]["file"] if k in self.done else self.folder / CHUNKS / f"{k}.missing"
            if not f.is_file():
                raise StoreError(f"the chunk {k} recorded as done is not in {self.folder / CHUNKS} (removed during "
                                 "the run?): run the same command again to compute it")
            out.append(read_table(f))
        return out

    def finish(self, files: list, extra: dict | None = None) -> None:
        """The derived files are written: the manifest and the marker say the store is complete."""
        self.write_manifest(complete=True, extra=extra)
        listed = sorted(set(files) | {MANIFEST} | {self.done[k]["file"] for k, _ in self.chunks})
        output.write_json(self.folder / output.MARKER, {"kind": self.kind, "complete": True, "store": True, "files": listed})
