"""The study runner: chunks of a study computed in-process (``--workers 0``), on a local Dask
cluster of N processes (``--workers N``) or on an existing dask.distributed scheduler
(``--scheduler tcp://HOST:PORT``), each finished chunk handed to the client, which writes it to the
study's store (bindings.runner.store) once.

Connecting to a scheduler is bounded (``connect_timeout``, CONNECT_TIMEOUT_S by default): an
address where nothing answers the Dask protocol (no server, a web server, garbage), or a scheduler
that has no worker within that time, is a ClusterError, never a wait without end.

Faults: a worker that dies mid-chunk loses nothing: the scheduler gives its tasks to another
worker (a task that kills ``distributed.scheduler.allowed-failures`` + 1 workers, 4 by default,
fails as KilledWorker and is reported as a failed chunk); a chunk whose task raises is reported
with its key and inputs, the other chunks go on, and the command exits with EXIT_CHUNKS. Every
task checks that the worker's code version is the client's (bindings.runner.store.code_version()).
"""
from __future__ import annotations

import logging
import os
import signal
import sys
import time
from pathlib import Path

from . import store as _store

# tests only: a folder; every task, once computed, writes <folder>/<key>.<pid>.started and waits
# (at most FAULT_HOLD_MAX_S) for <folder>/release before it returns, so a test can SIGKILL the
# worker while it holds a computed chunk, deterministically (tests/runner/test_cluster.py)
FAULT_HOLD = "DRM_SWEEP_FAULT_HOLD"
FAULT_HOLD_MAX_S = 120.0
EXIT_CHUNKS = 4  # some chunks failed (the rest are in the store; a re-run computes only those)
CONNECT_TIMEOUT_S = 10.0  # seconds: the scheduler's answer, then its first worker


class ClusterError(ValueError):
    """A scheduler that cannot be reached, workers whose code differs (the message says which)."""


class VersionMismatch(RuntimeError):
    pass


def call(fn, version: str, key: str, *args):
    """What a task runs on a worker: ``fn(*args)`` after checking the worker runs the same code."""
    mine = _store.code_version()
    if mine != version:
        raise VersionMismatch(f"this worker runs code version {mine}, the client {version}: install the same "
                              "version of drm-kernels on every worker")
    res = fn(*args)
    hold = os.environ.get(FAULT_HOLD)
    if hold:
        _fault_hold(Path(hold), key)
    return res


def _fault_hold(folder: Path, key: str) -> None:
    (folder / f"{key}.{os.getpid()}.started").touch()
    end = time.monotonic() + FAULT_HOLD_MAX_S
    while not (folder / "release").exists() and time.monotonic() < end:
        time.sleep(0.02)


def default_workers() -> int:
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except (AttributeError, OSError):
        return max(os.cpu_count() or 1, 1)


class Runner:
    """``with Runner(workers, scheduler) as r: r.run(tasks, done, failed)``"""

    def __init__(self, workers: int | None = None, scheduler: str | None = None, quiet: bool = False,
                 connect_timeout: float = CONNECT_TIMEOUT_S):
        self.workers = default_workers() if workers is None and scheduler is None else workers
        self.scheduler = scheduler
        self.connect_timeout = float(connect_timeout)
        self.quiet = quiet
        self.client = None
        self.cluster = None

    @property
    def serial(self) -> bool:
        return self.scheduler is None and self.workers == 0

    def describe(self) -> str:
        if self.scheduler:
            return f"the scheduler at {self.scheduler}"
        return "in this process (serial)" if self.serial else f"a local Dask cluster of {self.workers} processes"

    def __enter__(self):
        if self.serial:
            return self
        import dask
        from distributed import Client, LocalCluster
        # one thread a worker: the C kernels hold the GIL, a second thread would only wait
        t = self.connect_timeout
        dask.config.set({"distributed.worker.daemon": False, "distributed.comm.timeouts.connect": t})
        try:
            if self.scheduler:
                # Client(timeout=) does not bound the handshake: a server that accepts the connection
                # and never answers in Dask's protocol (a web server) would hold it for ever
                why = probe(self.scheduler, t)
                if why:
                    raise ClusterError(f"{self.scheduler} {why} (--connect-timeout {t:g} s)")
                self.client = Client(self.scheduler, timeout=t)
                try:
                    self.client.wait_for_workers(1, timeout=t)
                except TimeoutError:
                    raise ClusterError(f"the scheduler at {self.scheduler} has no worker after {t:g} s "
                                       "(--connect-timeout): start one with dask worker "
                                       f"{self.scheduler}") from None
            else:
                # a terminal's Ctrl-C goes to the whole process group: the worker processes, started
                # from threads that block SIGINT (a mask they inherit, through exec too), never get it
                # (each would print its own traceback); this process gets it once the cluster is up
                # and stops the cluster whole, where a half-built one fails again at exit
                # (multiprocessing's resource tracker, started by the first worker's start, would
                # unblock SIGINT in the thread that starts it: it is started here, first)
                from multiprocessing import resource_tracker
                resource_tracker.ensure_running()
                mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
                try:
                    # the workers' logs are silenced up to CRITICAL: a task's error reaches the client
                    # with its future; what they would log at ERROR is their lost heartbeat when the
                    # cluster is stopped under them (a Ctrl-C), a traceback that says nothing
                    self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                                host="127.0.0.1", dashboard_address=None,
                                                silence_logs=logging.CRITICAL)
                    self.client = Client(self.cluster)
                finally:
                    signal.pthread_sigmask(signal.SIG_SETMASK, mask)
                # a thread of a worker may unblock SIGINT (its own multiprocessing does): the
                # workers ignore it for good, the client stops them when it is interrupted
                self.client.run(_ignore_sigint)
        except ClusterError:
            self.__exit__(None, None, None)
            raise
        except (OSError, TimeoutError) as exc:
            self.__exit__(None, None, None)
            raise ClusterError(f"cannot reach {self.describe()}: {exc or type(exc).__name__}") from None
        except BaseException:  # Ctrl-C while it starts: what was started is stopped
            self.__exit__(None, None, None)
            raise
        return self

    def __exit__(self, *exc):
        for obj in (self.client, self.cluster):
            if obj is not None:
                try:
                    obj.close()
                except Exception:  # closing after a fault: nothing more to do
                    pass
        self.client = self.cluster = None
        return False

    def run(self, tasks: list, done, failed, desc: str = "chunks") -> None:
        """``tasks``: [(key, fn, args)]; ``done(key, result)`` for each finished one (in the order
        they finish), ``failed(key, exc)`` for each that raised. fn must be importable by name on
        the workers (a module-level function of bindings)."""
        from ..cli.progress import progress
        version = _store.code_version()
        with progress(total=len(tasks), desc=desc, unit="chunk", disable=self.quiet) as bar:
            if self.serial:
                for key, fn, args in tasks:
                    try:
                        res = call(fn, version, key, *args)
                    except (KeyboardInterrupt, SystemExit, MemoryError):
                        raise
                    except Exception as exc:  # a chunk that raises is reported, the rest go on
                        failed(key, exc)
                    else:
                        done(key, res)
                    bar.update(1)
                return
            from distributed import as_completed
            futures = [self.client.submit(call, fn, version, key, *args, key=key, pure=False, retries=0)
                       for key, fn, args in tasks]
            try:
                for fut in as_completed(futures):
                    if fut.status == "error":
                        failed(fut.key, fut.exception())
                    elif fut.status == "cancelled":
                        failed(fut.key, RuntimeError("the task was cancelled (the scheduler restarted or lost it)"))
                    else:
                        done(fut.key, fut.result())
                    fut.release()
                    bar.update(1)
            finally:
                for f in futures:
                    f.release()


def _ignore_sigint() -> bool:
    """Run on each worker of the local cluster (in its event loop, the main thread)."""
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread: a Ctrl-C may then print the worker's traceback, nothing worse
        return False
    return True


def probe(address: str, timeout: float) -> str | None:
    """None if a Dask scheduler answers at ``address`` within ``timeout`` seconds (its identity, over
    Dask's own protocol); else why not, in words."""
    import asyncio
    from distributed.comm import connect

    async def ask():
        comm = await connect(address, timeout=timeout)
        try:
            await comm.write({"op": "identity"})
            return await comm.read()
        finally:
            comm.abort()
    try:
        answer = asyncio.run(asyncio.wait_for(ask(), timeout))
    except (TimeoutError, asyncio.TimeoutError):
        return f"did not answer as a Dask scheduler within {timeout:g} s (nothing listening there, or not Dask)"
    except (KeyboardInterrupt, SystemExit):
        raise
    except Exception as exc:  # a server that answers something else: any error of reading it
        return f"does not answer as a Dask scheduler ({describe_error(exc)[:200]})"
    if not (isinstance(answer, dict) and answer.get("type") == "Scheduler"):
        return f"answers, but not as a Dask scheduler ({str(answer)[:120]!r})"
    return None


def describe_error(exc: BaseException) -> str:
    text = f"{type(exc).__name__}: {exc}"
    return " ".join(text.split())[:500]


def say(msg: str) -> None:
    print(msg, file=sys.stderr)
