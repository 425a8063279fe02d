"""Where a campaign's episodes run: a local pool of worker processes, or a Dask distributed cluster.

Both backends take the same jobs and the same episode function
(:func:`executive.execution.job.run_episode`) and report each finished episode to the caller, in
the order they finish; the caller (:mod:`executive.execution.campaign`) is the one writer of results.

:class:`LocalPool` (the default, no scheduler needed) runs each episode in a process of its
own, at most ``workers`` at a time, forked from a ``forkserver`` that has imported the
simulator stack once (so a new process costs milliseconds, not the imports). One process per
episode is what makes a crash cost exactly its episode: a process that dies — a segfault, the
kernel's OOM killer — without sending its result is that episode, recorded as
``worker_crashed`` with its exit signal, and the pool goes on. Each process opens and closes
its own PyBullet DIRECT client (:func:`~executive.execution.runner.run_task` does, per episode), and
ignores SIGINT: Ctrl-C is the campaign's to handle (it stops the pool, which kills what runs).

:class:`DaskPool` submits the same function to a ``distributed`` scheduler
(``--cluster tcp://host:8786``). A worker that dies running an episode is retried by the
scheduler on another worker; one that keeps killing workers ends as ``KilledWorker``, recorded
as ``worker_crashed`` like a local crash.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import sys
import time
import traceback
import uuid
from collections import deque
from collections.abc import Callable, Sequence
from multiprocessing.connection import wait
from typing import Any

from executive.execution.job import EpisodeJob, EpisodeOutput, crashed_record

__all__ = ["EpisodeFn", "Done", "LocalPool", "DaskPool", "available_cores"]

EpisodeFn = Callable[[EpisodeJob], EpisodeOutput]
#: Called with each finished job and what it produced (a crash already turned into a record).
Done = Callable[[EpisodeJob, EpisodeOutput], None]
_PRELOAD = ["executive.execution.job", "executive.execution.runner"]


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _child(fn: EpisodeFn, job: EpisodeJob, conn: Any) -> None:
    """A worker process: ignore Ctrl-C (the parent stops us), run the episode, send the output."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        out = ("ok", fn(job))
    except BaseException as exc:  # a bug in the episode function: its episode, not the campaign
        out = ("error", f"{type(exc).__name__}: {exc}".replace("\n", " ")[:300], traceback.format_exc(limit=5))
    conn.send(out)
    conn.close()


def _death(exitcode: int | None) -> str:
    if exitcode is not None and exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = "unknown"
        return f"worker process died: killed by signal {-exitcode} ({name}) before it reported"
    return f"worker process died: exit code {exitcode} before it reported"


class LocalPool:
    """At most ``workers`` episode processes at a time on this machine (module docstring)."""

    def __init__(self, workers: int | None = None, *, fn: EpisodeFn | None = None, poll_s: float = 0.2) -> None:
        from executive.execution.job import run_episode

        self.workers = max(1, workers or available_cores())
        self.fn = fn or run_episode
        self.poll_s = poll_s
        self._ctx = mp.get_context("forkserver")
        # the server imports these once (only the first pool of a process starts it): the simulator stack, the
        # main module (else every child re-runs it) and the episode function's module
        module = getattr(self.fn, "__module__", None)
        self._ctx.set_forkserver_preload([*_PRELOAD, "__main__", *([module] if module not in (None, "__main__") else [])])

    def describe(self) -> str:
        return f"{self.workers} local worker process{'es' if self.workers != 1 else ''}"

    @staticmethod
    def _start_server() -> None:
        """Start the forkserver with this process's ``sys.path`` (CPython 3.11's forkserver drops it, so it could
        not preload a module found only through it, and every child would import that module again)."""
        from multiprocessing import forkserver

        old = os.environ.get("PYTHONPATH")
        os.environ["PYTHONPATH"] = os.pathsep.join(p or os.getcwd() for p in sys.path)
        try:
            forkserver.ensure_running()
        finally:
            if old is None:
                os.environ.pop("PYTHONPATH", None)
            else:
                os.environ["PYTHONPATH"] = old

    def run(self, jobs: Sequence[EpisodeJob], done: Done, stop: Callable[[], bool]) -> bool:
        """Run ``jobs``; ``done`` for each as it finishes. Returns False when ``stop()`` ended it early
        (the running episodes are killed and not reported)."""
        queue = deque(jobs)
        running: list[tuple[Any, Any, EpisodeJob, float]] = []
        if queue:
            self._start_server()
        try:
            while queue or running:
                if stop():
                    return False
                while queue and len(running) < self.workers:
                    job = queue.popleft()
                    recv, send = self._ctx.Pipe(duplex=False)
                    proc = self._ctx.Process(target=_child, args=(self.fn, job, send), daemon=True,
                                             name=f"episode-{job.index}-{job.controller}")
                    proc.start()
                    send.close()  # the child holds the only write end: EOF on recv means it died
                    running.append((proc, recv, job, time.perf_counter()))
                ready = set(wait([r for _p, r, _j, _t in running] + [p.sentinel for p, _r, _j, _t in running],
                                 timeout=self.poll_s))
                if stop():  # a Ctrl-C may have reached a child before it ignored SIGINT: not a crash to record
                    return False
                still = []
                for proc, recv, job, t0 in running:
                    if recv not in ready and proc.sentinel not in ready:
                        still.append((proc, recv, job, t0))
                        continue
                    msg = None
                    try:
                        msg = recv.recv() if recv.poll() else None
                    except (EOFError, OSError):
                        msg = None
                    if msg is None and proc.is_alive():  # the pipe stirred but nothing came yet
                        still.append((proc, recv, job, t0))
                        continue
                    proc.join(timeout=10)
                    recv.close()
                    wall = time.perf_counter() - t0
                    if msg is None:
                        done(job, EpisodeOutput(crashed_record(job, _death(proc.exitcode), wall_s=wall)))
                    elif msg[0] == "ok":
                        done(job, msg[1])
                    else:
                        done(job, EpisodeOutput(crashed_record(job, f"the episode function raised {msg[1]}",
                                                               wall_s=wall)))
                running = still
            return True
        finally:
            for proc, recv, _job, _t in running:  # stopped (or the caller raised): nothing half-run is kept
                proc.kill()
                proc.join(timeout=10)
                recv.close()


class DaskPool:
    """The episodes on a Dask distributed scheduler at ``address`` (``tcp://host:8786``) (module docstring)."""

    def __init__(self, address: str, *, fn: EpisodeFn | None = None, poll_s: float = 0.25,
                 connect_timeout_s: float = 20.0) -> None:
        from executive.execution.job import run_episode

        self.address = address
        self.fn = fn or run_episode
        self.poll_s = poll_s
        self.connect_timeout_s = connect_timeout_s

    def describe(self) -> str:
        return f"the Dask scheduler at {self.address}"

    def connect(self) -> Any:
        """A client of the scheduler. Raises OSError (one line) when it cannot be reached."""
        from distributed import Client

        try:
            return Client(self.address, timeout=f"{self.connect_timeout_s}s", set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise OSError(f"cannot reach the Dask scheduler at {self.address}: {exc}") from None

    def run(self, jobs: Sequence[EpisodeJob], done: Done, stop: Callable[[], bool]) -> bool:
        from distributed import KilledWorker

        client = self.connect()
        try:
            tag = uuid.uuid4().hex[:8]
            pending = {client.submit(self.fn, job, key=f"episode-{job.index}-{job.controller}-{tag}", pure=False,
                                     retries=0): job for job in jobs}
            t0 = {f: time.perf_counter() for f in pending}
            while pending:
                if stop():
                    client.cancel(list(pending))
                    return False
                finished = [f for f in pending if f.done()]
                if not finished:
                    time.sleep(self.poll_s)
                    continue
                for f in finished:
                    job = pending.pop(f)
                    wall = time.perf_counter() - t0[f]
                    try:
                        out = f.result()
                    except KilledWorker as exc:
                        out = EpisodeOutput(crashed_record(job, f"Dask worker died running it ({exc})"[:300], wall_s=wall))
                    except Exception as exc:  # noqa: BLE001 - the episode function raised on the worker
                        out = EpisodeOutput(crashed_record(job, f"the episode function raised {type(exc).__name__}: "
                                                                f"{exc}"[:300], wall_s=wall))
                    done(job, out)
            return True
        finally:
            client.close()
