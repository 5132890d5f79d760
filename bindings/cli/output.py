"""Output helpers: every file is written to a temporary name and renamed into place, so an
interrupted run never leaves a truncated CSV, JSON or PNG behind; every output folder is written
as a temporary sibling and renamed into place when complete (staged_folder), so an interrupted
run never leaves a folder that mixes two runs; locked() keeps a second process out of a folder
that a run is writing."""
from __future__ import annotations

import itertools
import json
import os
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path


def atomic_write(path: Path, write) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
        # mkstemp makes the file 0600; give it the mode an ordinary open() would have
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def write_text(path, text: str) -> Path:
    return atomic_write(path, lambda fh: fh.write(text.encode()))


def write_json(path, obj) -> Path:
    return write_text(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


def save_figure(fig, path, **kwargs) -> Path:
    kwargs.setdefault("dpi", 120)
    kwargs.setdefault("bbox_inches", "tight")
    return atomic_write(path, lambda fh: fig.savefig(fh, format=Path(path).suffix.lstrip("."), **kwargs))


# -- one run, one folder ------------------------------------------------------------------------------
# A run writes its whole output folder into a temporary sibling (``.NAME.tmp-<pid>-<random>``) and
# renames it into place when complete: the old folder is renamed aside, the new one in, the old one
# removed. An interrupted run leaves the previous folder as it was and no mixture of two runs.
# MARKER, written last into the folder, says which kind of run wrote it and its files; an existing
# folder is replaced only by a run of the same kind (or if it is empty, or holds a LEGACY file of
# that kind from before the marker), so --out never deletes someone's unrelated files.
MARKER = ".drm-run.json"
_COMMITTED: dict = {}  # folder -> the mark() of its last commit in this process
_CLOCK = itertools.count()


def mark() -> int:
    """A point in this process's sequence of commits: committed(folder, since=mark())."""
    return next(_CLOCK)


class OutputError(ValueError):
    """An output folder that cannot be used; the message says why."""


def _why(exc: OSError) -> str:
    return exc.strerror or str(exc)


def _target(folder) -> Path:
    """The folder a run replaces: absolute; a symbolic link is followed (the link stays)."""
    p = Path(os.path.abspath(folder))
    return Path(os.path.realpath(p)) if p.is_symlink() else p


def _kind_of(folder: Path):
    try:
        return json.loads((folder / MARKER).read_text()).get("kind")
    except (OSError, ValueError, AttributeError):
        return None


def check_out_folder(folder, kind: str, legacy=()) -> Path:
    """Before any computation: OutputError, saying why, unless a run of ``kind`` can replace
    ``folder`` as a whole (its parent is made and proved writable). Returns the target path."""
    shown = Path(folder)
    p = _target(folder)
    cwd = Path.cwd().resolve()
    if p == cwd or p in cwd.parents:
        raise OutputError(f"{shown} is the current folder or contains it: a run replaces its output folder "
                          "as a whole; choose a subfolder")
    if p.exists() and not p.is_dir():
        raise OutputError(f"{shown} exists and is not a folder")
    if p.is_dir():
        if os.path.ismount(p):
            raise OutputError(f"{shown} is a mount point and cannot be replaced; choose a folder inside it")
        try:
            entries = sorted(e.name for e in p.iterdir())
        except OSError as exc:
            raise OutputError(f"cannot read {shown}: {_why(exc)}") from None
        found = _kind_of(p) if MARKER in entries else None
        if MARKER in entries and found != kind:
            raise OutputError(f"{shown} holds the output of another kind of run ({found or 'unreadable'}), "
                              f"not of {kind}: not replacing it; choose another folder")
        if entries and MARKER not in entries and not set(entries) & set(legacy):
            raise OutputError(f"{shown} holds files that are not a previous output of {kind} (e.g. {entries[0]!r}; "
                              f"no {MARKER}): not replacing them; choose a new or empty folder")
    anc = p.parent
    while not anc.exists() and anc != anc.parent:
        anc = anc.parent
    if not anc.is_dir():
        raise OutputError(f"cannot create {shown}: {anc} is a file, not a folder")
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".write-test.", dir=p.parent)
        try:
            os.write(fd, b"\0" * 4096)  # a full disk fails here (or at fsync), not after the run
            os.fsync(fd)
        finally:
            os.close(fd)
            os.unlink(tmp)
    except OSError as exc:
        raise OutputError(f"cannot write {shown}: {_why(exc)}") from None
    return p


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


def _remove_stale(p: Path) -> None:
    """Temporary and set-aside folders of ``p`` left by a process that no longer runs (killed)."""
    import re
    import shutil
    pat = re.compile(re.escape(f".{p.name}.") + r"(tmp|old)-(\d+)-\w+$")
    try:
        siblings = list(p.parent.iterdir())
    except OSError:
        return
    for s in siblings:
        m = pat.match(s.name)
        if m and int(m.group(2)) != os.getpid() and not _alive(int(m.group(2))):
            shutil.rmtree(s, ignore_errors=True)


def swap_in(tmp: Path, p: Path) -> None:
    """Rename tmp to p; an existing p is renamed aside first and removed after (restored if the
    second rename fails or is interrupted)."""
    import secrets
    import shutil
    old = p.parent / f".{p.name}.old-{os.getpid()}-{secrets.token_hex(4)}" if os.path.lexists(p) else None
    try:
        if old is not None:
            os.rename(p, old)
        os.rename(tmp, p)
    except BaseException:
        if old is not None and os.path.lexists(old) and not os.path.lexists(p):
            os.rename(old, p)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def lock_path(folder) -> Path:
    p = _target(folder)
    return p.parent / f".{p.name}.lock"


@contextmanager
def locked(folder):
    """``with locked(DIR):`` this process alone writes DIR (and its temporary siblings): an
    exclusive flock on the sibling file ``.NAME.lock``, which holds the holder's pid; the OS
    releases it when the process ends, however it ends (a file left by a killed run is taken over).
    OutputError, naming the holder's pid, if another process holds it. The file is removed on the
    way out, while still locked; a run that opened it just before checks, once it holds the lock,
    that the name still leads to the file it locked, and tries again if not."""
    import fcntl
    shown = Path(folder)
    path = lock_path(folder)
    path.parent.mkdir(parents=True, exist_ok=True)
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = b""
            for _ in range(50):  # the holder writes its pid just after it takes the lock
                holder = os.pread(fd, 32, 0).strip()
                if holder:
                    break
                time.sleep(0.01)
            os.close(fd)
            raise OutputError(f"{shown} is being written by another run (pid "
                              f"{holder.decode(errors='replace') or '?'}, holding {path}): wait for it to end, "
                              "or choose another --out") from None
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)  # locked a file its holder had just removed: again, on the file the name holds now
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield path
    finally:
        try:
            os.unlink(path)
        except OSError:
            pass
        os.close(fd)  # the lock goes with the descriptor


def committed(folder, since: int = -1) -> bool:
    """True if a staged_folder(folder) of this process was renamed into place after mark() gave
    ``since``."""
    return _COMMITTED.get(_target(folder), -1) > since


@contextmanager
def staged_folder(folder, kind: str, legacy=()):
    """``with staged_folder(DIR, kind) as tmp:`` write every file of the run into ``tmp``; on a
    normal exit DIR is replaced by it (MARKER written last), on an exception (Ctrl-C included) tmp
    is removed and DIR left as it was."""
    import shutil
    p = check_out_folder(folder, kind, legacy)
    _remove_stale(p)
    tmp = Path(tempfile.mkdtemp(prefix=f".{p.name}.tmp-{os.getpid()}-", dir=p.parent))
    try:
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o777 & ~mask)  # mkdtemp's 0700 -> what mkdir would make
        yield tmp
        files = sorted(str(f.relative_to(tmp)) for f in tmp.rglob("*") if f.is_file() and f.name != MARKER)
        write_json(tmp / MARKER, {"kind": kind, "complete": True, "files": files})
        swap_in(tmp, p)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    _COMMITTED[p] = next(_CLOCK)
